<robot name=><link name="upper_arm"></link><joint name="o"type="revolute"><parent link="upper_arm"/>
<child link="upper_arm"/><limit effort="5"velocity="0"/></joint></robot>