# The planner's /outcome JSON as a message (msg_docs/outcome.md): the same values, key by key.
string id
string text
string status        # stopped, max_steps, timeout, rejected or preempted
string reason
string[] actions
CellPose[] poses     # the start pose, then the pose after each action
CellPose[<=1] final_pose   # empty where the JSON has null (the instruction never started)
int64 final_seq      # -1 where the JSON has null
int32 sentences
int32 replans
