# The experiment of Lin, Chang, Dopfer and Wang (JISE 2012), section 4.2, as a scene for
# `strata sim`: an 8.4 m x 8.4 m room with four tables whose tops (0.70-0.74 m) the 20 cm
# laser plane misses and whose legs it hits, two chairs (seats at 0.43-0.47 m), and the
# robot of section 4.1 (SICK S200 at 20 cm, Bumblebee 23 cm above it) driving one loop
# 1 m inside the walls. The tables stand in a pinwheel 0.8 m inside the loop, so that
# the forward-looking camera has each table top's underside and edges in view at
# 1-4 m on the legs that pass it. Format: docs/formats.md, 'Scene file'.
scene: paper-room
seed: 7
boxes:
  # Walls, 10 cm thick, 2.5 m high; the inner faces bound a 8.2 m x 8.2 m floor.
  - {name: wall_s, min: [0.0, 0.0, 0.0], max: [8.4, 0.1, 2.5], texture: {kind: noise, scale: 0.04}}
  - {name: wall_n, min: [0.0, 8.3, 0.0], max: [8.4, 8.4, 2.5], texture: {kind: noise, scale: 0.04}}
  - {name: wall_w, min: [0.0, 0.1, 0.0], max: [0.1, 8.3, 2.5], texture: {kind: noise, scale: 0.04}}
  - {name: wall_e, min: [8.3, 0.1, 0.0], max: [8.4, 8.3, 2.5], texture: {kind: noise, scale: 0.04}}
  # Table 1: 1.6 m x 0.8 m top, 5 cm legs 5 cm in from the corners.
  - {name: table1_top, min: [1.50, 1.80, 0.70], max: [3.10, 2.60, 0.74], texture: {kind: noise, scale: 0.02}}
  - {name: table1_leg1, min: [1.55, 1.85, 0.0], max: [1.60, 1.90, 0.70]}
  - {name: table1_leg2, min: [3.00, 1.85, 0.0], max: [3.05, 1.90, 0.70]}
  - {name: table1_leg3, min: [3.00, 2.50, 0.0], max: [3.05, 2.55, 0.70]}
  - {name: table1_leg4, min: [1.55, 2.50, 0.0], max: [1.60, 2.55, 0.70]}
  # Table 2: 0.8 m x 1.6 m top, 5 cm legs 5 cm in from the corners.
  - {name: table2_top, min: [5.80, 1.50, 0.70], max: [6.60, 3.10, 0.74], texture: {kind: noise, scale: 0.02}}
  - {name: table2_leg1, min: [5.85, 1.55, 0.0], max: [5.90, 1.60, 0.70]}
  - {name: table2_leg2, min: [6.50, 1.55, 0.0], max: [6.55, 1.60, 0.70]}
  - {name: table2_leg3, min: [6.50, 3.00, 0.0], max: [6.55, 3.05, 0.70]}
  - {name: table2_leg4, min: [5.85, 3.00, 0.0], max: [5.90, 3.05, 0.70]}
  # Table 3: 1.6 m x 0.8 m top, 5 cm legs 5 cm in from the corners.
  - {name: table3_top, min: [5.30, 5.80, 0.70], max: [6.90, 6.60, 0.74], texture: {kind: noise, scale: 0.02}}
  - {name: table3_leg1, min: [5.35, 5.85, 0.0], max: [5.40, 5.90, 0.70]}
  - {name: table3_leg2, min: [6.80, 5.85, 0.0], max: [6.85, 5.90, 0.70]}
  - {name: table3_leg3, min: [6.80, 6.50, 0.0], max: [6.85, 6.55, 0.70]}
  - {name: table3_leg4, min: [5.35, 6.50, 0.0], max: [5.40, 6.55, 0.70]}
  # Table 4: 0.8 m x 1.6 m top, 5 cm legs 5 cm in from the corners.
  - {name: table4_top, min: [1.80, 5.30, 0.70], max: [2.60, 6.90, 0.74], texture: {kind: noise, scale: 0.02}}
  - {name: table4_leg1, min: [1.85, 5.35, 0.0], max: [1.90, 5.40, 0.70]}
  - {name: table4_leg2, min: [2.50, 5.35, 0.0], max: [2.55, 5.40, 0.70]}
  - {name: table4_leg3, min: [2.50, 6.80, 0.0], max: [2.55, 6.85, 0.70]}
  - {name: table4_leg4, min: [1.85, 6.80, 0.0], max: [1.90, 6.85, 0.70]}
  # Chair 1: 45 cm seat at 0.43-0.47 m, 4 cm legs, backrest to 0.9 m.
  - {name: chair1_seat, min: [2.00, 2.75, 0.43], max: [2.45, 3.20, 0.47], texture: {kind: noise, scale: 0.02}}
  - {name: chair1_back, min: [2.00, 3.16, 0.47], max: [2.45, 3.20, 0.90], texture: {kind: noise, scale: 0.02}}
  - {name: chair1_leg1, min: [2.02, 2.77, 0.0], max: [2.06, 2.81, 0.43]}
  - {name: chair1_leg2, min: [2.39, 2.77, 0.0], max: [2.43, 2.81, 0.43]}
  - {name: chair1_leg3, min: [2.39, 3.14, 0.0], max: [2.43, 3.18, 0.43]}
  - {name: chair1_leg4, min: [2.02, 3.14, 0.0], max: [2.06, 3.18, 0.43]}
  # Chair 2: 45 cm seat at 0.43-0.47 m, 4 cm legs, backrest to 0.9 m.
  - {name: chair2_seat, min: [5.90, 5.20, 0.43], max: [6.35, 5.65, 0.47], texture: {kind: noise, scale: 0.02}}
  - {name: chair2_back, min: [5.90, 5.20, 0.47], max: [6.35, 5.24, 0.90], texture: {kind: noise, scale: 0.02}}
  - {name: chair2_leg1, min: [5.92, 5.22, 0.0], max: [5.96, 5.26, 0.43]}
  - {name: chair2_leg2, min: [6.29, 5.22, 0.0], max: [6.33, 5.26, 0.43]}
  - {name: chair2_leg3, min: [6.29, 5.59, 0.0], max: [6.33, 5.63, 0.43]}
  - {name: chair2_leg4, min: [5.92, 5.59, 0.0], max: [5.96, 5.63, 0.43]}
floor: {texture: {kind: noise, scale: 0.05, contrast: 0.6}}
ceiling: {height: 2.5, texture: {kind: noise, scale: 0.08, contrast: 0.5}}
robot:
  radius: 0.2
  height: 0.5
  laser: {height: 0.20, fov_deg: 270, step_deg: 0.5, max_range: 50.0, range_sigma: 0.01, rate_hz: 10}
  # A lower rate than the laser's keeps the dataset small (see docs/formats.md). 4 Hz, half the
  # paper's rate (120 ms per frame), so that each table top's far half, in view only from 3-6 m
  # on the leg before it, is seen in enough frames (pipelines/paper_2p5d.yaml's fused map finds
  # 89.2 % of the obstacle cells at 2 Hz, 91.0 % at 4 Hz; the dataset is 144 MB).
  camera: {above_laser: 0.23, baseline: 0.12, hfov_deg: 60, width: 640, height: 480, rate_hz: 4, pitch_deg: 0, noise_sigma: 1.0}
  odometry: {trans_sigma: 0.02, rot_sigma_deg: 1.0, drift_deg: 0.5}   # per metre / per radian travelled
  path: {waypoints: [[1.0, 1.0], [7.4, 1.0], [7.4, 7.4], [1.0, 7.4], [1.0, 1.0]], speed: 0.3, turn_rate_deg: 30}
ground_truth: {resolution: 0.05, z_min: 0.05, z_max: 1.2}
