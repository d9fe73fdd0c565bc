"""docs/paper-reproduction.md is what the committed study JSON gives, and that JSON covers the
studies as they are defined now.

What this checks: regenerating the markdown from docs/studies/<study>/<study>.json gives the
committed file byte for byte, and each JSON holds exactly the variants the study defines today
(labels and overrides), from a full-resolution run with run-ups. What it does not: recompute the
numbers (the campaign tests check the code that computes them, at reduced resolution). After a
change to a study or to the physics, regenerate both with

    ersfd-rig study all --output docs/studies --doc docs/paper-reproduction.md
"""
import json
from pathlib import Path

from ersfd_rig.campaign import reproduction, studies
from ersfd_rig.physics.parameters import load_parameters

REPO = Path(__file__).resolve().parents[2]
DOC = REPO / "docs" / "paper-reproduction.md"
STUDIES = REPO / "docs" / "studies"
REGENERATE = "ersfd-rig study all --output docs/studies --doc docs/paper-reproduction.md"


def test_the_document_is_generated_from_the_committed_study_json():
    docs, paths = reproduction.load_documents(STUDIES)
    assert [d["study"]["name"] for d in docs] == list(studies.PAPER_STUDIES)
    assert DOC.read_text() == reproduction.markdown(docs), f"docs/paper-reproduction.md is stale: {REGENERATE}"


def test_the_committed_study_json_holds_the_studies_as_defined_now():
    base = load_parameters()
    docs, _ = reproduction.load_documents(STUDIES)
    for doc in docs:
        st = studies.paper_study(doc["study"]["name"], base)
        assert doc["study"] == json.loads(json.dumps(st.to_dict())), f"{st.name} changed: {REGENERATE}"
        assert [v["overrides"] for v in doc["variants"]] == [json.loads(json.dumps(v.overrides)) for v in st.variants]
        assert doc["options"]["points"] == 201 and doc["options"]["time_domain"], st.name
        assert all(v["status"] == "ok" for v in doc["variants"]), st.name
