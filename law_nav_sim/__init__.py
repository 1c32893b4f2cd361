"""The SAIL worlds and their simulator: maps, poses, actions, line-of-sight observations."""
