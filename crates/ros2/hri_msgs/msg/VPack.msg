# What the vision found in one image (topic v_pack).
std_msgs/Header header
uint64 image_id                            # the image analysed
uint64 capture_id                          # the capture request it answers (0: none)
Detection[] detections
sensor_msgs/RegionOfInterest[] rois        # the regions examined
