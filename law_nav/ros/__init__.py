"""The ROS side of law_nav: the planner and recorder nodes, the planner client, child processes."""
