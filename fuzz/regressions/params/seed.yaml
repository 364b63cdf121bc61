kind: pd
K_P: [100, 100, 50, 50]
lambda: 0.5
lq: {mu: 2}
