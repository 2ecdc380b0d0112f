# A second room for the paper's 2.5D pipeline, laid out independently of scenes/paper_room.yaml
# and never used to tune a parameter: it checks that pipelines/paper_2p5d.yaml's figures are not
# an artefact of one room. A 6.8 m x 9.8 m office: a desk (top 0.72-0.75 m) with a chair pushed
# to its south side, a long table (0.69-0.72 m), a coffee table whose top (0.40-0.43 m) sits at
# the camera's height, a solid cabinet the laser sees, and the same robot as the paper room
# driving one clockwise loop with a dent around the desk. The laser-plane ground truth is the
# paper room's (boxes overlapping 0.05-1.2 m). Format: docs/formats.md, 'Scene file'.
scene: office-room
seed: 11
boxes:
  # Walls, 10 cm thick, 2.5 m high.
  - {name: wall_s, min: [0.0, 0.0, 0.0], max: [7.0, 0.1, 2.5], texture: {kind: noise, scale: 0.04}}
  - {name: wall_n, min: [0.0, 9.9, 0.0], max: [7.0, 10.0, 2.5], texture: {kind: noise, scale: 0.04}}
  - {name: wall_w, min: [0.0, 0.1, 0.0], max: [0.1, 9.9, 2.5], texture: {kind: noise, scale: 0.04}}
  - {name: wall_e, min: [6.9, 0.1, 0.0], max: [7.0, 9.9, 2.5], texture: {kind: noise, scale: 0.04}}
  # Desk: 1.4 m x 0.7 m top at 0.72-0.75 m, 5 cm legs.
  - {name: desk1_top, min: [2.13, 2.02, 0.72], max: [3.53, 2.72, 0.75], texture: {kind: noise, scale: 0.02}}
  - {name: desk1_l1, min: [2.16, 2.05, 0.0], max: [2.21, 2.10, 0.72]}
  - {name: desk1_l2, min: [3.45, 2.05, 0.0], max: [3.50, 2.10, 0.72]}
  - {name: desk1_l3, min: [3.45, 2.64, 0.0], max: [3.50, 2.69, 0.72]}
  - {name: desk1_l4, min: [2.16, 2.64, 0.0], max: [2.21, 2.69, 0.72]}
  # Long table: 0.9 m x 2.0 m top at 0.69-0.72 m.
  - {name: t2_top, min: [4.27, 4.13, 0.69], max: [5.17, 6.13, 0.72], texture: {kind: noise, scale: 0.02}}
  - {name: t2_l1, min: [4.30, 4.16, 0.0], max: [4.35, 4.21, 0.69]}
  - {name: t2_l2, min: [5.09, 4.16, 0.0], max: [5.14, 4.21, 0.69]}
  - {name: t2_l3, min: [5.09, 6.05, 0.0], max: [5.14, 6.10, 0.69]}
  - {name: t2_l4, min: [4.30, 6.05, 0.0], max: [4.35, 6.10, 0.69]}
  # Coffee table: 1.0 m x 0.6 m top at 0.40-0.43 m, 4 cm legs.
  - {name: ct_top, min: [1.93, 6.87, 0.40], max: [2.93, 7.47, 0.43], texture: {kind: noise, scale: 0.02}}
  - {name: ct_l1, min: [1.96, 6.90, 0.0], max: [2.00, 6.94, 0.40]}
  - {name: ct_l2, min: [2.86, 6.90, 0.0], max: [2.90, 6.94, 0.40]}
  - {name: ct_l3, min: [2.86, 7.40, 0.0], max: [2.90, 7.44, 0.40]}
  - {name: ct_l4, min: [1.96, 7.40, 0.0], max: [2.00, 7.44, 0.40]}
  # Cabinet against the north wall, solid to 1.1 m: the laser sees it.
  - {name: cabinet, min: [5.57, 9.33, 0.0], max: [6.47, 9.83, 1.1], texture: {kind: noise, scale: 0.03}}
  # Chair on the desk's south side, backrest to the south.
  - {name: ch_seat, min: [2.62, 1.42, 0.44], max: [3.07, 1.87, 0.48], texture: {kind: noise, scale: 0.02}}
  - {name: ch_back, min: [2.62, 1.42, 0.48], max: [3.07, 1.46, 0.92], texture: {kind: noise, scale: 0.02}}
  - {name: ch_l1, min: [2.64, 1.44, 0.0], max: [2.68, 1.48, 0.44]}
  - {name: ch_l2, min: [3.01, 1.44, 0.0], max: [3.05, 1.48, 0.44]}
  - {name: ch_l3, min: [3.01, 1.81, 0.0], max: [3.05, 1.85, 0.44]}
  - {name: ch_l4, min: [2.64, 1.81, 0.0], max: [2.68, 1.85, 0.44]}
floor: {texture: {kind: noise, scale: 0.05, contrast: 0.6}}
ceiling: {height: 2.5, texture: {kind: noise, scale: 0.08, contrast: 0.5}}
robot:
  radius: 0.2
  height: 0.5
  laser: {height: 0.20, fov_deg: 270, step_deg: 0.5, max_range: 50.0, range_sigma: 0.01, rate_hz: 10}
  camera: {above_laser: 0.23, baseline: 0.12, hfov_deg: 60, width: 640, height: 480, rate_hz: 4, pitch_deg: 0, noise_sigma: 1.0}
  odometry: {trans_sigma: 0.02, rot_sigma_deg: 1.0, drift_deg: 0.5}   # per metre / per radian travelled
  path: {waypoints: [[1.0, 1.0], [1.0, 9.0], [6.0, 9.0], [6.0, 3.3], [3.8, 3.3], [3.8, 1.0], [1.0, 1.0]], speed: 0.3, turn_rate_deg: 30}
ground_truth: {resolution: 0.05, z_min: 0.05, z_max: 1.2}
