"""The planner node (``ros2 run law_nav planner``): instructions in, actions out, one outcome each.

Topics and parameters are documented in ``msg_docs/``. The node is a thin adapter: the logic
(lock-step protocol, decoding, busy policy) is in ``law_nav.planner.worker.Planner``.

It is a managed (lifecycle) node, as Nav2's are: ``configure`` loads and warms the model,
``activate`` starts serving ``/instruction``, ``deactivate`` stops (instructions in flight end
``preempted``, new ones are ``rejected``), ``cleanup`` frees the model. With ``autostart`` (the
default) it configures and activates itself at start-up, so ``ros2 run law_nav planner`` serves at
once and bad parameters or a bad model make it exit with status 1. A transition the current state
does not have is answered ``success: false``; after ``shutdown`` (state ``finalized``) the process
exits. It publishes ``/diagnostics`` once a second in every state, and with ``decode:=beam`` its plan
for the running sentence on ``/plan``. Beam decoding is ``law-nav evaluate``'s (``law_nav.decoding``),
reranked by the ``speaker`` when there is one for the model's fold.
"""
import itertools
import json
import sys
import time
from dataclasses import fields

import torch
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Path as PathMsg
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.exceptions import ParameterException
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from std_msgs.msg import String

from law_nav import decoding
from law_nav.checkpoint import load_policy
from law_nav.greedy import warm
from law_nav.model_files import ModelError, package_folders, training_maps
from law_nav.planner.jobs import count
from law_nav.planner.settings import Settings
from law_nav.planner.worker import Planner
from law_nav_sim import interface, rviz
from law_nav_sim.node_main import run_node

SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE
FINALIZED_GRACE = 1.0   # seconds between the shutdown transition's answer and the process exit


def shipped_model(name):
    """The installed ``share/law_nav/models/NAME``, else the source checkout's ``models/NAME``."""
    *installed, checkout = package_folders()
    return str(next((f / 'models' / name for f in installed if (f / 'models' / name).is_dir()),
                    checkout / 'models' / name))


def default_model():
    """The shipped ``models/default``."""
    return shipped_model('default')


DEFAULT_SPEAKER = 'default-speaker'    # the speaker of models/default's fold
NO_SPEAKER = 'none'


def as_text(value):
    """A text parameter's value as text: ``-p reorient:=off`` arrives as YAML's false, 0.5 as a double."""
    if isinstance(value, bool):
        return 'on' if value else 'off'
    return str(value)


THREADS = (1, 'torch CPU threads; one decision at a time runs fastest on one, above all on a busy '
              'machine')
MODEL_ABOUT = "folder of member-*.pt files (an ensemble) to decode with; '' is the default"
SPEAKER_ABOUT = (f"folder of speaker-*.pt files (law-nav train-speaker on the model's fold) that "
                 f"chooses among beam decoding's final routes; '' is the shipped models/"
                 f"{DEFAULT_SPEAKER}, used if it was trained on the model's fold; {NO_SPEAKER}: "
                 f"the beam's best route")
AUTOSTART = (True, 'configure and activate at start-up (exit 1 if that fails); false: wait '
                   'unconfigured for the lifecycle services (configure, activate, ...)')


def parameters():
    """{name: (default, description)} of every planner parameter."""
    return {'model': (default_model(), MODEL_ABOUT), 'speaker': ('', SPEAKER_ABOUT), 'threads': THREADS,
            'autostart': AUTOSTART, **Settings.descriptions()}


class StepTimer:
    """The latency of a step: from the observation answering an action to the next action sent.

    Also an instruction's time to its first action: from its arrival to the first action sent
    after it (the planning of a beam decoder; for an instruction that arrives while none runs).
    """

    def __init__(self):
        """No step timed yet."""
        self.last = None          # seconds, of the latest step
        self.history = None       # a list: every step's latency is appended (benchmarks)
        self.first_actions = None  # a list: every instruction's time to its first action (benchmarks)
        self._sent = False        # an action is out and its answer not yet here
        self._answered = None     # when the answer to the last action arrived
        self._instructed = None   # when the latest instruction arrived, until its first action

    def observed(self):
        """An observation arrived (call before the planner sees it)."""
        if self._sent:
            self._sent, self._answered = False, time.perf_counter()

    def instructed(self):
        """An instruction arrived: its first action was decided on an older observation."""
        self._answered, self._instructed = None, time.perf_counter()

    def sent(self):
        """An action was published."""
        if self._instructed is not None and self.first_actions is not None:
            self.first_actions.append(time.perf_counter() - self._instructed)
        self._instructed = None
        if self._answered is not None:
            self.last = time.perf_counter() - self._answered
            if self.history is not None:
                self.history.append(self.last)
        self._sent, self._answered = True, None


class PlannerNode(LifecycleNode):
    """Follow ``/instruction`` texts with a trained model: ``/action`` out, ``/outcome`` per text."""

    def __init__(self, **kwargs):
        """Declare the parameters; with ``autostart``, configure and activate.

        Raise ModelError or ValueError if the autostart configure fails.
        """
        super().__init__('planner', **kwargs)
        self._refuse_impossible_transitions()
        self.model = self._declare('model', default_model(), MODEL_ABOUT) or default_model()
        self.speaker = self._declare('speaker', '', SPEAKER_ABOUT)
        self.threads = self._declare('threads', *THREADS)
        autostart = self._declare('autostart', *AUTOSTART)
        self.settings = Settings(**{name: self._declare(name, default, about)
                                    for name, (default, about) in Settings.descriptions().items()})
        self.planner = self.policy = None
        self.active, self.served, self.failure = False, 0, None
        self.steps = StepTimer()
        self._ids = itertools.count(1)   # automatic instruction ids, unique for the node's life
        self._endpoints = []
        self.diagnostics_pub = interface.publisher(self, DiagnosticArray, interface.DIAGNOSTICS)
        self.create_timer(interface.DIAGNOSTICS_PERIOD, self._publish_diagnostics)
        self._raise = autostart   # a failed configure at start-up raises instead of logging
        if autostart:
            if self.trigger_configure() != SUCCESS:
                raise self.failure
            self.trigger_activate()
        else:
            self.get_logger().info('unconfigured (autostart false): waiting for configure')
        self._raise = False

    def _declare(self, name, default, about):
        """Declare a read-only parameter; a text one takes any value as its text (``as_text``)."""
        text = isinstance(default, str)
        descriptor = ParameterDescriptor(description=about, read_only=True, dynamic_typing=text)
        value = self.declare_parameter(name, default, descriptor).value
        return as_text(value) if text else value

    def _refuse_impossible_transitions(self):
        """Answer ``success: false`` to a change_state transition the current state does not have.

        rclpy 7.1.6 raises RCLError ("Transition is not registered") from its own service
        callback instead, which ends the spin and the process, and the client gets no answer.
        """
        change_state = self._service_change_state.callback

        def guarded(request, response):
            possible = {t[0]: t[1] for t in self._state_machine.available_transitions}
            wanted = request.transition
            if wanted.label or wanted.id in possible:   # rclpy looks a label up in this state itself
                return change_state(request, response)
            known = {t[0]: t[1] for t in self._state_machine.transition_graph}
            self.get_logger().warning(
                f'change_state refused: transition {wanted.id}'
                + (f' ({known[wanted.id]})' if wanted.id in known else '')
                + f' is not possible in state {self._state_machine.current_state[1]} '
                f'(possible: {", ".join(possible.values())})')
            response.success = False
            return response
        self._service_change_state.callback = guarded

    # -- lifecycle ---------------------------------------------------------------------------
    def on_configure(self, state):
        """Load and warm the model and create the endpoints (FAILURE if the model or settings are bad)."""
        try:
            if self.threads < 1:
                raise ValueError(f'threads must be at least 1, not {self.threads}')
            torch.set_num_threads(self.threads)
            try:
                policy = load_policy(self.model)
            except ModelError as e:
                raise ModelError(f'{e}; set the model parameter (model:=DIR) to a folder of '
                                 'member-*.pt files, e.g. one written by law-nav train') from None
            warm(policy)
            reranker = self._reranker(policy)
            if self.settings.decode == 'beam':
                decoding.warm(policy, reranker)
            self.planner = Planner(policy, self.settings, self._send_action, self._send_outcome,
                                   can_send=lambda: self.action_pub.get_subscription_count() > 0,
                                   log=self.get_logger().error, send_plan=self._send_plan,
                                   reranker=reranker, ids=self._ids)
        except (ModelError, ValueError) as e:
            self.failure = e
            if not self._raise:
                self.get_logger().error(f'configure failed: {e}')
            return FAILURE
        self.policy = policy
        self.action_pub = interface.publisher(self, String, interface.ACTION)
        self.outcome_pub = interface.publisher(self, String, interface.OUTCOME)
        self.plan_pub = interface.publisher(self, PathMsg, interface.PLAN)
        self.observation_sub = interface.subscription(self, String, interface.OBSERVATION,
                                                      self._on_observation, interface.EVERY_OBSERVATION)
        self._endpoints = [self.action_pub, self.outcome_pub, self.plan_pub, self.observation_sub,
                           interface.subscription(self, String, interface.INSTRUCTION, self._on_instruction)]
        s = self.settings
        shown = ', '.join(f'{f.name} {getattr(s, f.name)!r}' for f in fields(s))
        spoken = f'speaker {self.speaker_folder}' if reranker else 'no speaker'
        self.get_logger().info(f'ready: model {self.model} ({policy.model.members} members, '
                               f'{training_maps(policy.meta)}), {spoken}, {self.planner.language.name} '
                               f'instructions (lang {policy.lang}), '
                               f'{count(self.threads, "torch thread")}; {shown}')
        return SUCCESS

    def _reranker(self, policy):
        """The speaker's ``decoding.Rerank`` for ``policy``, or None (greedy, speaker none, no default).

        A speaker that was asked for and cannot be used is a ModelError; the default speaker is used
        only if it fits the model (a line says why not).
        """
        self.speaker_folder = self.speaker or shipped_model(DEFAULT_SPEAKER)
        if self.settings.decode != 'beam' or self.speaker == NO_SPEAKER:
            return None
        try:
            return decoding.load_reranker(self.speaker_folder, self.settings.speaker_weight, policy.meta)
        except ModelError as e:
            if self.speaker:
                raise ModelError(f'speaker {self.speaker}: {e}; set speaker:=DIR to a speaker of the '
                                 f"model's fold, or speaker:={NO_SPEAKER}") from None
            self.get_logger().info(f'no speaker: the default speaker does not fit this model ({e})')
            return None

    def on_activate(self, state):
        """Serve instructions."""
        self.active = True
        self.get_logger().info('active: following instructions')
        return super().on_activate(state)

    def on_deactivate(self, state):
        """Stop serving: instructions in flight end ``preempted``; new ones are ``rejected``."""
        self.active = False
        self.planner.preempt_all('the planner was deactivated')
        self.get_logger().info('inactive: instructions are rejected until activated again')
        return super().on_deactivate(state)

    def on_cleanup(self, state):
        """Free the model and the endpoints."""
        self._free()
        self.get_logger().info('unconfigured: model freed')
        return SUCCESS

    def on_shutdown(self, state):
        """Stop the worker and, once the transition is answered, end the process.

        A running instruction ends without an outcome, as on Ctrl-C; a finalized node has nothing
        left to do.
        """
        self._free()
        self.create_timer(FINALIZED_GRACE, self._exit)
        return SUCCESS

    def _exit(self):
        self.get_logger().info('finalized (shutdown transition): exiting')
        self.context.try_shutdown()   # ends the spin: main returns 0

    def _free(self):
        if self.planner is not None:
            self.planner.close()
        self.active, self.planner, self.policy = False, None, None
        self._destroy_endpoints()

    def _destroy_endpoints(self):
        for endpoint in self._endpoints:
            (self.destroy_publisher if hasattr(endpoint, 'publish') else
             self.destroy_subscription)(endpoint)
        self._endpoints = []

    # -- topics ------------------------------------------------------------------------------
    def _on_observation(self, msg):
        self.steps.observed()
        try:
            self.planner.observe(json.loads(msg.data))
        except ValueError:
            self.get_logger().warning(f'ignored an /observation that is not JSON: {msg.data[:80]!r}')

    def _on_instruction(self, msg):
        if not self.active:
            job = self.planner.reject(msg.data, 'the planner is inactive (lifecycle): activate it '
                                                'to follow instructions')
            self.get_logger().info(f'instruction {job} rejected: inactive')
            return
        self.steps.instructed()
        job = self.planner.instruct(msg.data)
        self.get_logger().info(f'instruction {job}: {msg.data[:80]!r}')

    def _send_action(self, action):
        self.action_pub.publish(String(data=action))
        self.steps.sent()

    def _send_outcome(self, outcome):
        self.outcome_pub.publish(String(data=json.dumps(outcome)))
        self.served += 1
        self.get_logger().info(f'instruction {outcome["id"]}: {outcome["status"]}: {outcome["reason"]}')

    def _send_plan(self, poses):
        self.plan_pub.publish(rviz.path(poses, self.get_clock().now().to_msg()))

    def _publish_diagnostics(self):
        state = self._state_machine.current_state[1]
        planner = self.planner
        status = planner.status() if planner else {'running': None, 'waiting': 0}
        # a sim takes /action and publishes /observation (a recorder or client only takes /action)
        connected = planner is not None and self.action_pub.get_subscription_count() > 0 and \
            self.observation_sub.get_publisher_count() > 0
        latency = self.steps.last
        values = {'state': state, 'model': self.model if planner else '',
                  'members': self.policy.model.members if self.policy else 0,
                  'decode': self.settings.decode, 'running': status['running'] or '',
                  'queue_length': status['waiting'], 'instructions_served': self.served,
                  'last_step_latency_ms': f'{1e3 * latency:.2f}' if latency is not None else '',
                  'sim_connected': connected}
        level = 'ok' if self.active and connected else 'warn'
        message = f'{state}, ' + ('sim connected' if connected else 'no sim on /action') + \
            f', {count(status["waiting"], "instruction")} waiting'
        self.diagnostics_pub.publish(rviz.diagnostics(self.get_clock().now().to_msg(),
                                                      self.get_name(), level, message, values))

    def destroy_node(self):
        """Stop the planner's worker thread, then the node."""
        if self.planner is not None:
            self.planner.close()
        super().destroy_node()


def main(args=None):
    """Run the planner until Ctrl-C or SIGTERM; return 1 if the model or parameters are bad."""
    return run_node(PlannerNode, 'planner', (ModelError, ValueError, ParameterException), args,
                    __doc__, parameters)


if __name__ == '__main__':
    sys.exit(main())
