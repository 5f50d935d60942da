# The planner's verdict when the mission ends (topic planner/status).
bool declared          # whether a scene cell was declared to hold the target
uint32 cell_x          # the declared scene cell
uint32 cell_y
float64 probability    # its probability
float64 point_x        # where in the map the target was declared (metres)
float64 point_y
uint64 analyses        # scene analyses done
string reason          # why the mission ended
float64 person_prior        # the person's reliability assumed at the start (0: nobody answered)
float64 person_reliability  # the reliability learned from answers that what the robot saw settled
uint32 answers_right        # answers that proved right
uint32 answers_wrong        # answers that proved wrong
