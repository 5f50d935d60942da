# A robot's HL belief over scene cells, for teammates and displays (topic belief).
std_msgs/Header header
string sender          # the robot that holds it
uint64 seq             # per-sender sequence number
uint32 index           # the sender's index in its team
uint32 width           # scene cells per row
uint32 height          # scene rows
float64[] probs        # probability per scene cell, row-major
float64[] evidence     # the sender's own cumulative log-likelihood per cell (empty for a robot alone)
bool has_position      # whether position_x/position_y hold where the sender is or is going
uint32 position_x
uint32 position_y
