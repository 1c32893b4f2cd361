# The sim's /observation JSON as a message (msg_docs/observation.md): the same values, key by key.
int64 seq
int64 episode
int64 step
string world
CellPose pose
string last_action   # '' where the JSON has null (after a reset, for rejected data)
string result        # reset, ok, blocked, stopped or rejected
string error
View view
