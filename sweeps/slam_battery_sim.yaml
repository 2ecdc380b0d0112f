# The simulated rooms' cases of the perturbed-log battery (issue #24): the paper room and the
# office room (strata sim), clean, with wheel slip (the right wheel reads 0.9 of its distance)
# and with a kidnap (the robot pushed 0.5 m sideways between two scans, 30 s in, odometry
# unaware), both front ends with loop closure; scored by the ATE against the simulator's ground
# truth. 3 variants x 2 front ends x 2 rooms = 12 runs.
#
#   build/bin/strata sim scenes/paper_room.yaml out/paper_room
#   build/bin/strata sim scenes/office_room.yaml out/office_room
#   build/bin/strata sweep sweeps/slam_battery_sim.yaml --out out/slam_battery_sim -j 2
#   python3 tools/battery_table.py out/slam_battery_sim
sweep: slam-battery-sim
version: 1
pipeline: pipelines/slam_battery.yaml
datasets:
  - name: paper_room
    path: out/paper_room
    set:
      - log.type=driver.dataset
      - log.path={data}
      - log.stereo=false
      - eval_slam.ground_truth={data}/trajectory.txt
      - eval_frontend.ground_truth={data}/trajectory.txt
  - name: office_room
    path: out/office_room
    set:
      - log.type=driver.dataset
      - log.path={data}
      - log.stereo=false
      - eval_slam.ground_truth={data}/trajectory.txt
      - eval_frontend.ground_truth={data}/trajectory.txt
axes:
  - name: frontend
    variants:
      - name: correlative
      - name: icp
        set: [slam.type=slam.icp]
  - name: perturbation
    variants:
      - name: clean
      - name: wheel_slip_0.9
        set: ["perturb.wheel_slip=[0.9, 0.5]"]
      - name: kidnap_0.5m
        set: ["perturb.kidnap=[30, 0, 0.5]"]
