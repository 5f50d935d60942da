rooms:
  - name: "corridor"
    cells: [2, 185, 717, 214]
  - name: "room 1"
    cells: [2, 2, 144, 182]
  - name: "room 2"
    cells: [147, 2, 287, 182]
  - name: "room 3"
    cells: [290, 2, 430, 182]
  - name: "room 4"
    cells: [433, 2, 573, 182]
  - name: "room 5"
    cells: [576, 2, 717, 182]
  - name: "room 6"
    cells: [2, 217, 120, 397]
  - name: "room 7"
    cells: [123, 217, 239, 397]
  - name: "room 8"
    cells: [242, 217, 358, 397]
  - name: "room 9"
    cells: [361, 217, 477, 397]
  - name: "room 10"
    cells: [480, 217, 596, 397]
  - name: "room 11"
    cells: [599, 217, 717, 397]
doors:
  - name: "door 1"
    cells: [63, 183, 82, 184]
  - name: "door 2"
    cells: [207, 183, 226, 184]
  - name: "door 3"
    cells: [350, 183, 369, 184]
  - name: "door 4"
    cells: [493, 183, 512, 184]
  - name: "door 5"
    cells: [636, 183, 655, 184]
  - name: "door 6"
    cells: [51, 215, 70, 216]
  - name: "door 7"
    cells: [171, 215, 190, 216]
  - name: "door 8"
    cells: [290, 215, 309, 216]
  - name: "door 9"
    cells: [409, 215, 428, 216]
  - name: "door 10"
    cells: [528, 215, 547, 216]
  - name: "door 11"
    cells: [648, 215, 667, 216]
