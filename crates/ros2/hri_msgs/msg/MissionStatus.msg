# The planner's verdict when the mission ends (topic planner/status).
bool declared          # whether a scene cell was declared to hold the target
uint32 cell_x          # the declared scene cell
uint32 cell_y
float64 probability    # its probability
float64 point_x        # where in the map the target was declared (metres)
float64 point_y
uint64 analyses        # scene analyses done
string reason          # why the mission ended
