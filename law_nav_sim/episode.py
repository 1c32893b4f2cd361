"""The simulator's bookkeeping, free of ROS: world, pose, episodes and message numbers.

The sim node is a thin adapter around ``Episodes``; the JSON it publishes is exactly what
``Episodes.reset`` and ``Episodes.act`` return (schemas in ``msg_docs/``).
"""
from law_nav_sim.observation import observe
from law_nav_sim.world import ACTIONS, DIRECTIONS, HEADINGS, WorldError, load_world

MAX_ECHO = 40   # characters of a rejected action quoted back in the error


def load(world_name):
    """Load a world like ``load_world``, reporting every kind of unusable map as WorldError."""
    try:
        return load_world(world_name)
    except WorldError:
        raise
    except (ValueError, TypeError, OSError) as e:   # e.g. a node without x, an unreadable file
        raise WorldError(f'{world_name}: not a usable map file ({e})') from None


def start_pose(world, start):
    """Return ``start`` ([x, y, heading]) as a Pose of ``world``, or raise WorldError."""
    start = list(start)
    if len(start) != 3:
        raise WorldError(f'start must be [x, y, heading], not {start}')
    return world.check_pose(start)


def action_error(data):
    """Return '' if ``data`` is exactly one action word, else why it is rejected."""
    if data in ACTIONS:
        return ''
    shown = repr(data[:MAX_ECHO]) + (f' (first {MAX_ECHO} of {len(data)} characters)'
                                     if len(data) > MAX_ECHO else '')
    return f'unknown action {shown}: the data must be exactly one of {", ".join(ACTIONS)}'


RESULTS = ('reset', 'ok', 'blocked', 'stopped', 'rejected')   # an observation's ``result``


def observation_problem(message):
    """'' if ``message`` is an /observation dict as msg_docs/observation.md says, else what is wrong.

    Checked: every key with its type, ``result`` and ``last_action`` among their words, a pose
    with a valid heading, and a view with an item and the four lines of sight.
    """
    if not isinstance(message, dict):
        return f'an observation must be a JSON object, not {type(message).__name__}'
    for key in ('seq', 'episode', 'step'):
        if type(message.get(key)) is not int:
            return f'"{key}" must be an integer'
    for key in ('world', 'error'):
        if not isinstance(message.get(key), str):
            return f'"{key}" must be a string'
    if message.get('result') not in RESULTS:
        return f'"result" must be one of {", ".join(RESULTS)}'
    if message.get('last_action') is not None and message['last_action'] not in ACTIONS:
        return f'"last_action" must be null or one of {", ".join(ACTIONS)}'
    pose = message.get('pose')
    if not isinstance(pose, dict) or any(type(pose.get(k)) is not int for k in ('x', 'y', 'heading')) \
            or pose['heading'] not in HEADINGS:
        return '"pose" must be {"x", "y", "heading"}: integers, heading 0, 90, 180 or 270'
    return view_problem(message.get('view'))


def view_problem(view):
    """'' if ``view`` is a line-of-sight view (``observe``), else what is wrong."""
    if not isinstance(view, dict) or not isinstance(view.get('item'), str):
        return '"view" must be an object with an "item" string'
    for direction in DIRECTIONS:
        line = view.get(direction)
        if not isinstance(line, dict) or type(line.get('blocked')) is not bool or \
                not isinstance(line.get('halls'), list):
            return f'"view.{direction}" must be {{"blocked": bool, "halls": [...]}}'
        for hall in line['halls']:
            if not isinstance(hall, dict) or \
                    not all(isinstance(hall.get(k), str) for k in ('floor', 'wall', 'item')):
                return f'each hall of "view.{direction}" must have "floor", "wall" and "item" strings'
    return ''


def pose_dict(pose):
    """Return a pose as {"x", "y", "heading"}."""
    return {'x': pose.x, 'y': pose.y, 'heading': pose.heading}


class Episodes:
    """A world, the current pose and episode, and the observation counter ``seq``.

    ``seq`` numbers every observation and never goes back, not even on reset. An episode runs
    from a reset (or the previous ``stop``) to a ``stop``; its ``path`` holds the start pose and
    then the pose after each action but the final ``stop``, so it is as long as ``actions``.
    """

    def __init__(self):
        """Start with no world; call ``reset`` before ``act``."""
        self.seq = 0
        self.episode = 0
        self.world = self.world_name = None

    def reset(self, world_name, start):
        """Begin a new episode in ``world_name`` at ``start``; return its first observation.

        Raise WorldError, changing nothing, if the world cannot be loaded or ``start`` is not
        one of its poses.
        """
        world = load(world_name)
        pose = start_pose(world, start)
        self.world, self.world_name = world, world_name
        self._begin(pose)
        return self._observation(None, 'reset')

    def act(self, data):
        """Execute one action word; return (observation, episode summary or None).

        Anything but exactly ``forward``, ``left``, ``right`` or ``stop`` is rejected: the
        observation's result is ``rejected``, with the reason in ``error``; the pose is unchanged.
        ``stop`` ends the episode (the summary) and begins the next one at the same pose.
        """
        error = action_error(data)
        if error:
            return self._observation(None, 'rejected', error), None
        self.pose, ok = self.world.step(self.pose, data)
        self.actions.append(data)
        if data != 'stop':
            self.path.append(self.pose)
            return self._observation(data, 'ok' if ok else 'blocked'), None
        summary = {'episode': self.episode, 'world': self.world_name,
                   'start': pose_dict(self.path[0]), 'path': [pose_dict(p) for p in self.path],
                   'actions': list(self.actions), 'final_pose': pose_dict(self.pose)}
        observation = self._observation('stop', 'stopped')
        self._begin(self.pose)
        return observation, summary

    def _begin(self, pose):
        self.episode += 1
        self.pose, self.path, self.actions = pose, [pose], []

    def _observation(self, action, result, error=''):
        self.seq += 1
        return {'seq': self.seq, 'episode': self.episode, 'step': len(self.actions),
                'world': self.world_name,
                'pose': pose_dict(self.pose), 'last_action': action, 'result': result,
                'error': error, 'view': observe(self.world, self.pose)}
