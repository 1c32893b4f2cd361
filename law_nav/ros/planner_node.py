"""The planner node (``ros2 run law_nav planner``): instructions in, actions out, one outcome each.

Topics and parameters are documented in ``msg_docs/``. The node is a thin adapter: the logic
(lock-step protocol, decoding, busy policy) is in ``law_nav.planner.worker.Planner``.

It is a managed (lifecycle) node, as Nav2's are: ``configure`` loads and warms the model,
``activate`` starts serving ``/instruction``, ``deactivate`` stops (instructions in flight end
``preempted``, new ones are ``rejected``), ``cleanup`` frees the model. With ``autostart`` (the
default) it configures and activates itself at start-up, so ``ros2 run law_nav planner`` serves at
once and bad parameters or a bad model make it exit with status 1. A transition the current state
does not have is answered ``success: false``; after ``shutdown`` (state ``finalized``) the process
exits. The settings (``law_nav.planner.settings``) may be set at run time, for the instructions
that arrive from then on; ``model``, ``speaker`` and ``threads`` only while unconfigured. It
publishes ``/diagnostics`` once a second in every state, and with ``decode:=beam`` its plan for the
running sentence on ``/plan``. Beam decoding is ``law-nav evaluate``'s (``law_nav.decoding``),
reranked by the ``speaker`` when there is one for the model's fold. Where law_nav_interfaces is
installed it also serves the ``follow_instruction`` action (``law_nav.ros.follow_action``) and
publishes each outcome as a typed message on ``/outcome_typed``; where not, one log line says so.
"""
import itertools
import json
import sys
import time
from dataclasses import fields, replace

import torch
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Path as PathMsg
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rclpy.parameter import Parameter
from std_msgs.msg import String

from law_nav import decoding
from law_nav.checkpoint import load_policy
from law_nav.greedy import warm
from law_nav.model_files import ModelError, package_folders, training_maps
from law_nav.planner.jobs import count
from law_nav.planner.settings import Settings
from law_nav.planner.worker import Planner, loaded_worlds
from law_nav.ros.follow_action import FollowServer
from law_nav_sim import interface, rviz
from law_nav_sim import typed as messages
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


def typed(default, value):
    """A parameter's value as the planner takes it: a text parameter's (``default`` text) as text."""
    return as_text(value) if isinstance(default, str) else value


# When a parameter may be set (its descriptor's additional_constraints)
RUN_TIME = 'settable at run time: the instructions that arrive after a change follow it'
CONFIGURE_TIME = 'read by configure: set it while unconfigured (deactivate, cleanup, set it, configure)'
START_UP = 'read-only: read at start-up only'
TO_UNCONFIGURED = {'active': 'deactivate, cleanup', 'inactive': 'cleanup'}   # transitions, by state

THREADS_ABOUT = ('torch CPU threads; one decision at a time runs fastest on one, above all on a busy '
                 'machine')
MODEL_ABOUT = "folder of member-*.pt files (an ensemble) to decode with; '' is the default"
SPEAKER_ABOUT = (f"folder of speaker-*.pt files (law-nav train-speaker on the model's fold) that "
                 f"chooses among beam decoding's final routes; '' is the shipped models/"
                 f"{DEFAULT_SPEAKER}, used if it was trained on the model's fold; {NO_SPEAKER}: "
                 f"the beam's best route")
AUTOSTART_ABOUT = ('configure and activate at start-up (exit 1 if that fails); false: wait '
                   'unconfigured for the lifecycle services (configure, activate, ...)')


def declared():
    """(name, default, description, when it may be set, (lowest, highest) or None) of every parameter."""
    limits = Settings.limits()
    return [('model', default_model(), MODEL_ABOUT, CONFIGURE_TIME, None),
            ('speaker', '', SPEAKER_ABOUT, CONFIGURE_TIME, None),
            ('threads', 1, THREADS_ABOUT, CONFIGURE_TIME, (1, 64)),
            ('autostart', True, AUTOSTART_ABOUT, START_UP, None),
            *((name, default, about, RUN_TIME, limits.get(name))
              for name, (default, about) in Settings.descriptions().items())]


def parameters():
    """{name: (default, description [when it may be set; its range])} of every parameter (--help)."""
    return {name: (default, f'{about} [{when}' + (f'; {limits[0]} to {limits[1]}]' if limits else ']'))
            for name, default, about, when, limits in declared()}


def descriptor(default, about, when, limits=None):
    """The ParameterDescriptor of a parameter.

    A text one takes any type (``as_text``), a number has its ``limits`` as its range, one read at
    start-up only is read-only.
    """
    described = ParameterDescriptor(description=about, additional_constraints=when,
                                    read_only=when == START_UP, dynamic_typing=isinstance(default, str))
    if limits and isinstance(default, float):
        described.floating_point_range = [FloatingPointRange(from_value=limits[0], to_value=limits[1])]
    elif limits:
        described.integer_range = [IntegerRange(from_value=limits[0], to_value=limits[1])]
    return described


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

        Raise ModelError or ValueError if the autostart configure fails, ParameterException if a
        parameter has the wrong type or is out of its range.
        """
        super().__init__(interface.PLANNER_NODE, **kwargs)
        self._refuse_impossible_transitions()
        values = {name: self._declare(name, *rest) for name, *rest in declared()}
        autostart = values['autostart']
        self.settings = Settings(**{name: values[name] for name in Settings.descriptions()})
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.model = self.speaker = self.speaker_folder = ''   # read by configure
        self._spoken = None      # the speaker's (model, vocabulary) once beam decoding loaded it, or
        #                          False: the default speaker does not fit the model
        self.planner = self.policy = None
        self.active, self.served, self.failure = False, 0, None
        self.steps = StepTimer()
        self._ids = itertools.count(1)   # automatic instruction ids, unique for the node's life
        self._endpoints = []
        self._follow = None   # the follow_instruction action server, while configured
        if messages.MISSING:
            self.get_logger().info(f'the follow_instruction action and /outcome_typed are off: '
                                   f'{messages.MISSING}; /instruction and /outcome (JSON) serve every client')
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

    def _declare(self, name, default, about, when, limits):
        """Declare a parameter (``descriptor``); return its value as the planner takes it (``typed``)."""
        described = descriptor(default, about, when, limits)
        return typed(default, self.declare_parameter(name, default, described).value)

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
            loaded_worlds(self.settings)   # bad settings fail before the model and the speaker load
            self.model = as_text(self.get_parameter('model').value) or default_model()
            self.speaker = as_text(self.get_parameter('speaker').value)
            self.speaker_folder = self.speaker or shipped_model(DEFAULT_SPEAKER)
            threads = self.get_parameter('threads').value
            torch.set_num_threads(threads)
            try:
                policy = load_policy(self.model)
            except ModelError as e:
                raise ModelError(f'{e}; set the model parameter (model:=DIR) to a folder of '
                                 'member-*.pt files, e.g. one written by law-nav train') from None
            warm(policy)
            self._spoken = None   # not a speaker an earlier configure loaded
            reranker = self._decoding(policy, self.settings, starts=True)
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
        if not messages.MISSING:
            self.outcome_typed_pub = interface.publisher(self, messages.Outcome, interface.OUTCOME_TYPED)
            self._endpoints.append(self.outcome_typed_pub)
            self._follow = FollowServer(self, self._instruct, lambda: self.active,
                                        lambda watch, reason: self.planner.cancel(watch, reason))
        s = self.settings
        shown = ', '.join(f'{f.name} {getattr(s, f.name)!r}' for f in fields(s))
        self.get_logger().info(f'ready: model {self.model} ({policy.model.members} members, '
                               f'{training_maps(policy.meta)}), {self._spoken_by(reranker)}, '
                               f'{self.planner.language.name} instructions (lang {policy.lang}), '
                               f'{count(threads, "torch thread")}; {shown}')
        return SUCCESS

    def _decoding(self, policy, settings, starts):
        """The reranker for ``settings`` (``_reranker``).

        When beam decoding ``starts`` (configure, or a change from greedy), one warm-up search
        first, so that no instruction pays for it.
        """
        reranker = self._reranker(policy, settings)
        if starts and settings.decode == 'beam':
            decoding.warm(policy, reranker)
        return reranker

    def _reranker(self, policy, settings):
        """The speaker's ``decoding.Rerank`` for ``settings``, or None (greedy, speaker none, no default).

        The speaker is loaded the first time beam decoding needs it (at configure, or when decode is
        set to beam), then kept until cleanup; ModelError if its ``speaker_weight`` cannot be had.
        """
        if settings.decode != 'beam' or self.speaker == NO_SPEAKER:
            return None
        if self._spoken is None:
            self._spoken = self._load_speaker(policy)
        if not self._spoken:
            return None
        return decoding.Rerank(*self._spoken, decoding.speaker_weights(self.speaker_folder,
                                                                       settings.speaker_weight))

    def _load_speaker(self, policy):
        """The speaker's (model, vocabulary) for ``policy``, or False if the default one does not fit it.

        A speaker that was asked for and cannot be used is a ModelError; the default speaker is used
        only if it fits the model (a line says why not).
        """
        try:
            return decoding.load_speaker(self.speaker_folder, policy.meta)
        except ModelError as e:
            if self.speaker:
                raise ModelError(f'speaker {self.speaker}: {e}; set speaker:=DIR to a speaker of the '
                                 f"model's fold, or speaker:={NO_SPEAKER}") from None
            self.get_logger().info(f'no speaker: the default speaker does not fit this model ({e})')
            return False

    def _spoken_by(self, reranker):
        return f'speaker {self.speaker_folder}' if reranker else 'no speaker'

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
        self.active, self.planner, self.policy, self._spoken = False, None, None, None
        self._destroy_endpoints()

    def _destroy_endpoints(self):
        if self._follow is not None:
            self._follow.destroy()
            self._follow = None
        for endpoint in self._endpoints:
            (self.destroy_publisher if hasattr(endpoint, 'publish') else
             self.destroy_subscription)(endpoint)
        self._endpoints = []

    # -- parameters --------------------------------------------------------------------------
    def _on_set_parameters(self, parameters):
        """Apply a change of parameters (``_change``), or refuse it with the reason."""
        try:
            self._change(parameters)
        except (ModelError, ValueError) as e:
            self.get_logger().warning(f'parameters refused: {e}')
            return SetParametersResult(successful=False, reason=str(e))
        return SetParametersResult(successful=True)

    def _change(self, parameters):
        """Check a change of parameters and apply it; ValueError or ModelError (nothing changes) if bad.

        The settings apply to the instructions that arrive after the change; a configured planner
        checks them as configure does, loading the world and, for decode beam, the speaker. A
        parameter configure reads may change only while the planner is unconfigured.
        """
        unset = ', '.join(p.name for p in parameters if p.type_ == Parameter.Type.NOT_SET)
        if unset:
            raise ValueError(f'{unset}: a planner parameter cannot be unset (undeclared)')
        held = ', '.join(p.name for p in parameters
                         if self.describe_parameter(p.name).additional_constraints == CONFIGURE_TIME)
        state = self._state_machine.current_state[1]
        if held and state in TO_UNCONFIGURED:
            raise ValueError(f'{held}: read by configure, and the planner is {state}: to change it, '
                             f'{TO_UNCONFIGURED[state]}, set it, then configure and activate')
        known = Settings.descriptions()
        changed = {p.name: typed(known[p.name][0], p.value) for p in parameters if p.name in known}
        if not changed:
            return
        settings = replace(self.settings, **changed)
        if self.planner is None:
            loaded_worlds(settings)   # checked now; configure takes them
            spoken = ''
        else:
            reranker = self._decoding(self.planner.policy, settings, starts=self.settings.decode != 'beam')
            self.planner.change(settings, reranker)
            spoken = f'; {self._spoken_by(reranker)}' if settings.decode == 'beam' else ''
        self.settings = settings
        shown = ', '.join(f'{name} {value!r}' for name, value in changed.items())
        self.get_logger().info(f'set {shown}: for the instructions that arrive from now on{spoken}')

    # -- topics ------------------------------------------------------------------------------
    def _on_observation(self, msg):
        self.steps.observed()
        try:
            self.planner.observe(json.loads(msg.data))
        except ValueError:
            self.get_logger().warning(f'ignored an /observation that is not JSON: {msg.data[:80]!r}')

    def _on_instruction(self, msg):
        self._instruct(msg.data)

    def _instruct(self, data, watch=None):
        """Hand the data of an instruction (and its ``watch``, ``jobs.Job``) to the planner."""
        if not self.active:
            job = self.planner.reject(data, 'the planner is inactive (lifecycle): activate it '
                                            'to follow instructions', watch)
            self.get_logger().info(f'instruction {job} rejected: inactive')
            return
        self.steps.instructed()
        job = self.planner.instruct(data, watch)
        self.get_logger().info(f'instruction {job}: {data[:80]!r}')

    def _send_action(self, action):
        self.action_pub.publish(String(data=action))
        self.steps.sent()

    def _send_outcome(self, outcome):
        self.outcome_pub.publish(String(data=json.dumps(outcome)))
        if not messages.MISSING:
            self.outcome_typed_pub.publish(messages.outcome(outcome))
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
