# Rigid robots that rotate (seed §7, Figs. 19-20): walls 3 thick with doors 6
# wide, which a 10 x 3 rectangle, a triangle and an L-shape pass only by turning.
version: 1
map: ../maps/narrow_door.png     # 160 x 120 cells
frame: grid
goal: [60, 60]                   # a room in the middle row
planner: {method: shortest}
robots:
  - name: cart                   # the seed's rectangle, 10 long and 3 wide
    start: [30, 15, 0]
    shape: {type: rectangle, length: 10, width: 3}
  - name: wedge                  # a triangle 7 long and 4 wide
    start: [140, 37, 180]
    shape: {type: polygon, points: [[-3, -2], [4, 0], [-3, 2]]}
  - name: ell                    # the L-shape of SPEC.md
    start: [120, 108, 90]
    shape: {type: polygon, points: [[-4, -1.5], [4, -1.5], [4, 1.5], [-1, 1.5], [-1, 4], [-4, 4]]}
  - {name: scout, start: [10, 60]}   # and a point robot, on the same map
