rooms:
  - name: "corridor"
    cells: [2, 65, 237, 94]
  - name: "room 1"
    cells: [2, 2, 119, 62]
  - name: "room 2"
    cells: [122, 2, 237, 62]
  - name: "room 3"
    cells: [2, 97, 79, 157]
  - name: "room 4"
    cells: [82, 97, 157, 157]
  - name: "room 5"
    cells: [160, 97, 237, 157]
doors:
  - name: "door 1"
    cells: [50, 63, 69, 64]
  - name: "door 2"
    cells: [169, 63, 188, 64]
  - name: "door 3"
    cells: [30, 95, 49, 96]
  - name: "door 4"
    cells: [109, 95, 128, 96]
  - name: "door 5"
    cells: [188, 95, 207, 96]
