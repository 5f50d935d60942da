# The AWS RoboMaker small house, over its real SLAM map (testdata/maps/small-house; the full corpus has the
# same map): four rooms (maps/small-house). The robot starts in the living room facing the big table half
# a metre ahead, so the person must find open floor elsewhere to show it the target. The blue box is the
# target; the blue bin is its look-alike.
map: ../testdata/maps/small-house/map.yaml
layout: ../maps/small-house/small-house.layout.yaml
start: {x: -6.075, y: 0.525, yaw: 1.5708}
target: blue box
objects:
  - class: blue box
    colour: [40, 60, 190]
    radius: 0.2
    height: 0.5
    texture: textures/blue-box.png
    place: {rooms: [living room, dining room, kitchen, bedroom]}
  - class: red cup
    colour: [200, 40, 40]
    radius: 0.12
    height: 0.3
    texture: textures/red-cup.png
    place: {rooms: [living room, dining room, kitchen, bedroom]}
  - class: green plant
    colour: [40, 150, 50]
    radius: 0.2
    height: 0.5
    texture: textures/green-plant.png
    place: {rooms: [living room, dining room, kitchen, bedroom]}
  - class: blue bin
    colour: [50, 70, 185]
    radius: 0.15
    height: 0.9
    texture: textures/blue-bin.png
    place: {rooms: [living room, dining room, kitchen, bedroom]}
people:
  - {name: person, reliability: 0.85, answer_seconds: 8}
lights:
  - {room: kitchen, gains: [1.1, 1.0, 0.9]}
