# A ROS example: Nav2's TurtleBot3 sandbox map (map_server YAML + PGM), so every
# coordinate is in the map's world frame: metres, and yaw in radians
# counter-clockwise from +x (REP-103).  Two robots with their own goals and goal
# headings, TurtleBot3 discs for the point starts, and a small AMR rectangle.
version: 1
map: ../maps/ros/tb3_sandbox.yaml
goal: [1.5, 0.5]                 # the default goal, for robots without their own
goal_tolerance: 0.3              # a goal where the robot does not fit moves at most 0.3 m
robot: {radius: 0.105}           # point robots plan as TurtleBot3 discs
planner: {method: shortest}      # clearance: the default 0.55 m from the centre (Nav2's)
robots:
  - {name: tb3_a, start: [-2.0, -0.5, 1.5708]}                       # to the default goal
  - {name: tb3_b, start: [0.5, 1.8, 0.0], goal: [-1.5, -1.6, 3.1416]}  # its own goal and yaw
  - name: amr
    start: [-1.6, 1.0, 0.0]
    goal: [0.0, -1.9, 1.5708]    # ends facing +y
    shape: {type: rectangle, length: 0.5, width: 0.35}
