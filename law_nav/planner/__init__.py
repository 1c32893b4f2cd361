"""The planner's logic, free of ROS: instructions in, one action at a time out, one outcome each.

``worker.Planner`` runs instructions one after another on a worker thread, in lock-step with the sim
(``lockstep.LockStep``): it decides an action from the current observation, hands it to
``send_action``, and decides the next one only from the observation that answers it (the first with
a higher ``seq``). Every instruction (``jobs.Job``) ends in exactly one outcome dict handed to
``send_outcome`` (``jobs.outcome``; ``law_nav.wire``, ``msg_docs/outcome.md``). ``settings.Settings``
are its parameters. ``law_nav.ros.planner_node`` is a thin ROS adapter around it; any other transport
can drive it too. This package file imports nothing, so that ``planner.settings`` or ``planner.jobs``
come without the model.
"""
