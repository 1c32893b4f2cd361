# A straight line of sight from the agent's pose (msg_docs/observation.md#view).
bool blocked   # no hall at all in this direction (halls is empty)
Hall[] halls   # nearest first, until the corridor ends
