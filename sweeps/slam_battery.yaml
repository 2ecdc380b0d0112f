# The perturbed-log battery of issue #24: each benchmark log clean and under one perturbation
# at a time (perturb.laser_odom, docs/perturb.md), both front ends with loop closure, the shipped
# defaults otherwise. Scored against the unperturbed log's relations (Kummerle et al. 2009); where
# a scan was dropped, its pose is interpolated between the poses around it (interpolate_gap 3 s),
# which adds the chord's error on turns (the clean run's trajectory, thinned and scored alike,
# is the reference: docs/slam_robustness.md). 16 variants x 2 front ends
# x 2 logs = 64 runs, about 15 minutes on 2 cores.
#
#   build/bin/strata sweep sweeps/slam_battery.yaml --out out/slam_battery -j 2
#   python3 tools/battery_table.py out/slam_battery
#
# The simulated rooms' cases (wheel slip, a kidnap) are sweeps/slam_battery_sim.yaml.
sweep: slam-battery
version: 1
pipeline: pipelines/slam_battery.yaml
datasets:
  - name: intel
    path: ../shared/data/intel/intel.bag
    set:
      - log.path={data}
      - eval_slam.ground_truth=../shared/data/intel/intel.relations
      - eval_frontend.ground_truth=../shared/data/intel/intel.relations
  - name: mit_csail
    path: ../shared/data/mit-csail/mit-csail.clf
    set:
      - log.type=driver.carmen
      - log.path={data}
      - log.laser=auto
      - eval_slam.ground_truth=../shared/data/mit-csail/mit-csail.relations
      - eval_frontend.ground_truth=../shared/data/mit-csail/mit-csail.relations
axes:
  - name: frontend
    variants:
      - name: correlative
      - name: icp
        set: [slam.type=slam.icp]
  - name: perturbation
    variants:
      - name: clean
      - name: scans_1_in_2
        set: [perturb.keep_every_scan=2, eval_slam.interpolate_gap=3,
              eval_frontend.interpolate_gap=3]
      - name: scans_1_in_4
        set: [perturb.keep_every_scan=4, eval_slam.interpolate_gap=3,
              eval_frontend.interpolate_gap=3]
      - name: scans_1_in_8
        set: [perturb.keep_every_scan=8, eval_slam.interpolate_gap=3,
              eval_frontend.interpolate_gap=3]
      - name: beams_1_in_2
        set: [perturb.beam_decimation=2]
      - name: beams_1_in_4
        set: [perturb.beam_decimation=4]
      - name: beam_count_5pct
        set: [perturb.beam_count_jitter=0.05]
      - name: odom_gap_1s
        set: [perturb.odom_gap=1]
      - name: odom_gap_2s
        set: [perturb.odom_gap=2]
      - name: odom_gap_5s
        set: [perturb.odom_gap=5]
      - name: odom_jump_1rad
        set: [perturb.odom_jump_turn=1]
      - name: odom_reset
        set: [perturb.odom_reset_at=300]
      - name: odom_late_0.2s
        set: [perturb.odom_delay=0.2]
      - name: scan_jitter_50ms
        set: [perturb.scan_stamp_jitter=0.05, eval_slam.stamp_tolerance=0.06,
              eval_frontend.stamp_tolerance=0.06]
      - name: shuffle_0.5s
        set: [perturb.shuffle_window=0.5]
      - name: invalid_beams_10pct
        set: [perturb.invalid_beam_fraction=0.1]
