# The demo mission (`make demo`): the shipped policy crosses an unseen simulated lake
# (data/maps/test/lake_900016.npz), flown by the firmware SITL and the real companion:
#   python hil_tests/fly.py --mission missions/demo.yaml --lake data/maps/test/lake_900016.npz --start 21.74 35.17 --heading 144.7
# Validate it with:   companion check missions/demo.yaml
# Relative paths are relative to this file.

# The simulator creates this serial port (a pseudo-terminal); on the boat it would be /dev/ttyUSB0.
link: serial://../runs/demo/link.pty:921600

# The local frame: the simulated lake's lower-left corner.
origin: {lat: 46.0, lon: 11.0}
target: {x: 12.75, y: 14.75}

depth_limit_m: 3.0
shallow_limit_m: 0.1
goal_radius_m: 1.0
area: {width_m: 50, height_m: 50}
geofence:
  - {x: 0.5, y: 0.5}
  - {x: 49.5, y: 0.5}
  - {x: 49.5, y: 49.5}
  - {x: 0.5, y: 49.5}

policy: ../models/default.onnx

# Firmware time; the simulator's episodes end after 80 s (400 steps of 0.2 s).
timeouts: {connect_s: 15, mission_s: 80}
on_link_loss: stop
log_dir: ../runs/demo/missions
