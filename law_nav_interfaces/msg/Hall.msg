# One hall segment in a line of sight (msg_docs/observation.md#view).
string floor   # concrete, yellow, flower, grass, brick, gravel, wood or blue
string wall    # butterfly, fish or tower
string item    # at the intersection the segment leads to; '' for none
