# The built-in office under lamps of narrow spectra (the light-adaptation sweep of docs/RESULTS.md): as
# worlds/office.yaml, but rooms 1, 3 and 5 (room 5 from 40 s into the run) are lit by lamps whose light
# reaches the camera's three filters unevenly, so each channel seen takes a share of its neighbours (`mix`,
# before the room's `gains`). Walls, floor and ceiling change by about the gains, saturated colours (the
# blue box) by more: no per-channel gains carry the target's colours to these lights.
#
# The built-in office: five rooms off a corridor (maps/office), the robot at the corridor's west end.
# The blue box (the default target), a red cup, a green plant and a blue bin (the box's look-alike: a
# similar blue, taller and narrower, ribbed where the box has a yellow band and logos) each go to a different
# room, drawn from the seed; their surfaces are the images in textures/ (scripts/make-textures draws them);
# door 4 closes 90 s into the run.
map: ../maps/office/office.yaml
layout: ../maps/office/office.layout.yaml
start: {room: corridor, x: 0.5}
target: blue box
objects:
  - class: blue box
    colour: [40, 60, 190]
    radius: 0.2
    height: 0.5
    texture: textures/blue-box.png
    place: {rooms: [room 1, room 2, room 3, room 4, room 5]}
  - class: red cup
    colour: [200, 40, 40]
    radius: 0.12
    height: 0.3
    texture: textures/red-cup.png
    place: {rooms: [room 1, room 2, room 3, room 4, room 5]}
  - class: green plant
    colour: [40, 150, 50]
    radius: 0.2
    height: 0.5
    texture: textures/green-plant.png
    place: {rooms: [room 1, room 2, room 3, room 4, room 5]}
  - class: blue bin
    colour: [50, 70, 185]
    radius: 0.15
    height: 0.9
    texture: textures/blue-bin.png
    place: {rooms: [room 1, room 2, room 3, room 4, room 5]}
  - class: purple bag
    colour: [135, 45, 150]
    radius: 0.15
    height: 0.45
    texture: textures/purple-bag.png
    place: {x: 6.5, y: 3.9}
    path: [[8.9, 3.9], [8.9, 1.6], [8.9, 3.9], [9.9, 3.9], [9.9, 6.2], [9.9, 3.9], [3.0, 3.9], [3.0, 1.6],
           [3.0, 3.9], [2.0, 3.9], [2.0, 6.2]]
    speed: 0.4
doors:
  - {door: door 4, close_at_s: 90}
people:
  - {name: person, reliability: 0.85, answer_seconds: 8}
lights:
  - {room: room 1, gains: [1.2, 1.0, 0.7], mix: [[0.8, 0.1, 0.1], [0.1, 0.8, 0.1], [0.1, 0.15, 0.75]]}
  - {room: room 3, gains: [0.8, 0.9, 1.1], mix: [[0.75, 0.15, 0.1], [0.1, 0.8, 0.1], [0.15, 0.1, 0.75]]}
  - {room: room 5, gains: [1.1, 1.05, 0.8], mix: [[0.8, 0.15, 0.05], [0.15, 0.75, 0.1], [0.1, 0.2, 0.7]], from_s: 40}
