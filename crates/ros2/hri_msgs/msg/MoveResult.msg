# How a navigation goal ended (topic move_base/result).
uint8 ARRIVED=0
uint8 CANCELED=1
uint8 NOT_ARRIVED=2
uint64 goal_id         # the goal's id
uint8 status           # ARRIVED, CANCELED or NOT_ARRIVED
string reason          # why, for NOT_ARRIVED ("no path to the goal")
