# A door opened or closed, or a request to open or close it (topics world/doors, world/door_commands).
string door            # the door's name in the map layout
bool closed            # closed now (or: to be closed)
