<robot name="r">
<link name="a"><inertial><mass value="1Ö