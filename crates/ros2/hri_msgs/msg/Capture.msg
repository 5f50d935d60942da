# A request to the camera: views images turning on the spot (topic camera/capture).
uint64 id              # chosen by the requester; images and v_packs carry it back
uint32 views           # images, evenly spaced over the full turn
float64 yaw_offset     # the first view's heading relative to the robot's, radians
uint32 frames          # images per view (1: a still; more: a clip, the robot holding still)
float64 interval_s     # seconds between a clip's images
