"""rviz/law_nav.rviz shows the law_nav topics, and only topics the nodes publish (checked statically:
RViz is not installable here; the topic tables it is checked against are checked over DDS)."""
import re

from conftest import REPO
from ruamel.yaml import YAML

from law_nav_sim import rviz

CONFIG = REPO / 'rviz' / 'law_nav.rviz'
DISPLAY_TYPES = {'rviz_default_plugins/MarkerArray': 'visualization_msgs/msg/MarkerArray',
                 'rviz_default_plugins/Pose': 'geometry_msgs/msg/PoseStamped',
                 'rviz_default_plugins/Path': 'nav_msgs/msg/Path'}


def documented_topics():
    """{topic: type} of every published topic in msg_docs' tables of the sim and the planner
    (test_msg_docs and test_planner_docs check those tables against the live nodes' graphs)."""
    rows = {}
    for page in ('README.md', 'planner.md'):
        text = (REPO / 'msg_docs' / page).read_text()
        rows.update(re.findall(r'^\| `(/\w+)` \| published topic \| `([\w/]+)`', text, re.M))
    return rows


def test_the_config_shows_every_rviz_topic_with_its_type_and_nothing_else():
    config = YAML(typ='safe').load(CONFIG.read_text())
    manager = config['Visualization Manager']
    assert manager['Global Options']['Fixed Frame'] == rviz.FRAME
    assert manager['Views']['Current']['Class'] == 'rviz_default_plugins/TopDownOrtho'
    shown = {}
    for display in manager['Displays']:
        if 'Topic' in display:
            topic = display['Topic']
            shown[topic['Value']] = DISPLAY_TYPES[display['Class']]
            assert topic['Reliability Policy'] == 'Reliable'
            assert topic['Durability Policy'] == 'Transient Local'   # all of them are latched
    [tf] = [d for d in manager['Displays'] if d['Class'] == 'rviz_default_plugins/TF']   # /tf: tf.md
    assert tf['Enabled'] and tf['Frames']['All Enabled']
    published = documented_topics()
    assert shown == {t: kind for t, kind in rviz.TOPICS.items() if t != '/diagnostics'}
    assert {t: published.get(t) for t in shown} == shown
