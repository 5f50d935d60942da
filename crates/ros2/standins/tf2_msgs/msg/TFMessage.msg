# tf2's message on /tf and /tf_static, field for field as ros2/geometry2 defines it: the transforms
# between frames, each with its parent frame in the header and its child frame.
geometry_msgs/TransformStamped[] transforms
