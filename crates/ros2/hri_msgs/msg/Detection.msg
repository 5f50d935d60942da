# One object the vision found in an image (hri_msgs/Detection).
string class_name      # the object's class, e.g. "blue box"
float64 distance       # metres from the robot
float64 bearing        # radians, robot frame, counter-clockwise from the heading
float64 probability    # how sure the vision is
