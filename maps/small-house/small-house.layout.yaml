# Rooms over the AWS RoboMaker small house's SLAM map (testdata/maps/small-house/map.yaml, 500x500 cells
# of 0.05 m, map cells counted from the bottom-left). Drawn by hand from the map: the partial wall across
# the west half splits the living room from the dining room; the kitchen is the middle, the bedroom the
# east end. The rooms open into each other without doors.
rooms:
  - name: "living room"
    cells: [64, 220, 199, 312]
  - name: "dining room"
    cells: [64, 135, 199, 219]
  - name: "kitchen"
    cells: [201, 135, 343, 359]
  - name: "bedroom"
    cells: [345, 135, 438, 313]
doors: []
