"""docs/topics.md against what a running node set advertises: every (topic, type, node) the
nodes publish is in the table and every table row is published."""
import re
from pathlib import Path

from ersfd_rig.ros.launcher import NodeSet, rig_nodes
from ros_harness import wait_until

DOC = Path(__file__).resolve().parents[2] / "docs" / "topics.md"
INFRASTRUCTURE = {"/rosout", "/parameter_events"}   # every rclpy node's, not the rig's
NODES = ("simulator", "ramp_controller", "analysis")


def documented() -> set[tuple[str, str, str]]:
    rows = set()
    for line in DOC.read_text().splitlines():
        m = re.match(r"\|\s*`([^`]+)`\s*\|\s*([\w/]+)\s*\|\s*(\w+)\s*\|", line)
        if m:
            topic, type_name, node = m.groups()
            package, name = type_name.split("/")
            rows.add(("/" + topic.lstrip("/"), f"{package}/msg/{name}", node))
    return rows


def advertised(node) -> set[tuple[str, str, str]]:
    out = set()
    running = set(node.get_node_names())
    for name in NODES:
        if name not in running:
            continue
        for topic, types in node.get_publisher_names_and_types_by_node(name, "/"):
            if topic in INFRASTRUCTURE or "/_" in topic:
                continue
            out.update((topic, t, name) for t in types)
    return out


def test_topic_document_matches_the_running_nodes(ros, tmp_path):
    rows = documented()
    assert len(rows) >= 15, f"table not parsed: {rows}"
    nodes = NodeSet(rig_nodes(None, [], analysis={"theory_points": 0}), tmp_path)
    nodes.start()
    try:
        node = ros.node("topic_inspector")
        wanted = {r[0] for r in rows}
        wait_until(lambda: wanted <= {t for t, _, _ in advertised(node)}, 60.0, "the documented topics")
        nodes.check()
        assert advertised(node) == rows
    finally:
        nodes.stop()


def test_foxglove_layout_reads_only_documented_topics_and_channels():
    """Every message path of the layout names a documented topic; order_tracking indices are
    the documented ones of the Table 1 probes (the node's own name list decides them)."""
    import json

    from ersfd_rig.nodes.monitoring import order_tracking_names
    from ersfd_rig.physics import load_parameters

    layout = json.loads((DOC.parent / "foxglove_layout.json").read_text())
    topics = {r[0] for r in documented()}
    names = order_tracking_names(load_parameters().probe_channels()[0])
    text = json.dumps(layout["configById"])
    paths = re.findall(r'"(/[\w/]+)[.\w\[\]:]*"', text)
    assert paths and {p for p in paths} <= topics, set(paths) - topics
    assert names.index("speed_rpm") == 24 and names.index("damper_x/amplitude_1x_um_pp") == 0
    assert names.index("disk_x/amplitude_1x_um_pp") == 8 and names.index("support3_x/amplitude_1x_um_pp") == 16
    panels = set(layout["configById"])
    assert set(re.findall(r'"(\w+![\w]+)"', json.dumps(layout["layout"]))) == panels
