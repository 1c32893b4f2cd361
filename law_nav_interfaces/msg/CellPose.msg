# A SAIL pose (msg_docs/README.md#conventions): an intersection and a heading.
int32 x         # grows to the right
int32 y         # grows downward
int32 heading   # degrees: 0 north, 90 east, 180 south, 270 west
