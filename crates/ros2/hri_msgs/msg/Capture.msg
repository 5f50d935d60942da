# A request to the camera: views images turning on the spot (topic camera/capture).
uint64 id              # chosen by the requester; images and v_packs carry it back
uint32 views           # images, evenly spaced over the full turn
