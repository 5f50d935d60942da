# The built-in office where the blue box has habits: it is in room 2 half the time, in room 5 a quarter,
# and in each of rooms 1, 3 and 4 one time in twelve (`weights`: drawn with them, seed by seed). A person
# of the office knows it (`World::target_habits`); the robot's prior is uniform. The other objects go to
# the rooms left, each equally often; no visitor; door 4 closes 90 s into the run; room 3 is dimmer and
# room 5 warmer than the reference light.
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
    place: {rooms: [room 1, room 2, room 3, room 4, room 5], weights: [1, 6, 1, 1, 3]}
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
doors:
  - {door: door 4, close_at_s: 90}
people:
  - {name: person, reliability: 0.85, answer_seconds: 8}
lights:
  - {room: room 3, gains: [0.8, 0.8, 0.75]}
  - {room: room 5, gains: [1.1, 1.0, 0.9]}
