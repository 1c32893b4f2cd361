"""``law-nav bench-planner`` over real DDS: the step latency and each decoding's time to its first action."""
import shutil

from conftest import REPO, needs_corpus
from helpers.models import HELD_OUT, held_out_model

from law_nav import bench_planner, rerank
from law_nav.ros.planner_node import PlannerNode


@needs_corpus
def test_the_benchmark_times_the_first_action_of_each_decoding_beside_the_reference(tmp_path):
    speaker = tmp_path / 'speaker'
    shutil.copytree(REPO / 'models' / 'vdev-speaker' / HELD_OUT, speaker,
                    ignore=shutil.ignore_patterns(rerank.WEIGHT_FILE))
    for kind in rerank.KINDS:
        rerank.store_weight(speaker, kind, {'weight': 0.5, 'norm': 'sum'})
    report = bench_planner.bench(PlannerNode, held_out_model(), HELD_OUT, 4, 0, speaker=str(speaker))
    assert report['same_actions_as_offline'] == '4/4'
    assert list(report['first_action']) == list(bench_planner.FIRST_ACTION)
    for name, timed in report['first_action'].items():
        assert timed['n'] == 4 and 0 < timed['median_ms'] <= timed['p99_ms'], name
        assert timed['p99_reference_steps'] == timed['p99_ms'] / report['reference_step_ms']
        assert timed['speaker'] == (name == 'beam + speaker + reorientation')
