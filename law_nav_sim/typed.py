"""law_nav_interfaces' typed messages, made from the JSON payloads (``msg_docs/interfaces.md``).

law_nav_interfaces is a rosidl package (the repository's ``law_nav_interfaces/``), built by
``./run.sh`` or colcon. Where it is not installed, ``MISSING`` says why (``''`` where it is): the
nodes then serve the JSON topics only and say so in one log line.
"""
try:
    from law_nav_interfaces.action import FollowInstruction
    from law_nav_interfaces.msg import CellPose, Hall, Line, Observation, Outcome, View
    MISSING = ''
except ImportError as e:   # a plain rclpy install: the JSON topics serve every client
    FollowInstruction = None
    MISSING = f'law_nav_interfaces is not installed ({e}; ./run.sh or colcon builds it)'

DIRECTIONS = ('forward', 'left', 'right', 'behind')
NO_SEQ = -1   # Outcome.final_seq where the JSON has null


def cell_pose(pose):
    """A pose dict ``{x, y, heading}`` as a CellPose."""
    return CellPose(x=pose['x'], y=pose['y'], heading=pose['heading'])


def view(seen):
    """An observation's ``view`` dict as a View."""
    lines = {d: Line(blocked=seen[d]['blocked'], halls=[Hall(**hall) for hall in seen[d]['halls']])
             for d in DIRECTIONS}
    return View(item=seen['item'], **lines)


def observation(seen):
    """An /observation dict (``msg_docs/observation.md``) as an Observation."""
    return Observation(seq=seen['seq'], episode=seen['episode'], step=seen['step'], world=seen['world'],
                       pose=cell_pose(seen['pose']), last_action=seen['last_action'] or '',
                       result=seen['result'], error=seen['error'], view=view(seen['view']))


def outcome(done):
    """An /outcome dict (``msg_docs/outcome.md``) as an Outcome (``attention`` is not carried)."""
    final = done['final_pose']
    return Outcome(id=done['id'], text=done['text'], status=done['status'], reason=done['reason'],
                   actions=done['actions'], poses=[cell_pose(p) for p in done['poses']],
                   final_pose=[cell_pose(final)] if final else [],
                   final_seq=NO_SEQ if done['final_seq'] is None else done['final_seq'],
                   sentences=done['sentences'], replans=done['replans'])
