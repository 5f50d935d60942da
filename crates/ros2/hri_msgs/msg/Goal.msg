# A navigation goal with its id (topics move_base/goal, navigation_goals).
uint64 id                          # chosen by the sender; move_base/result carries it back
geometry_msgs/PoseStamped pose     # where to go (frame map)
string sender                      # who asked (a node or a person)
