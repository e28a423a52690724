"""Every relative link and #anchor in the repository's Markdown resolves (tools/check_links.py).

A broken link is a page a reader cannot reach; the check needs no FMU and takes well under a
second."""
import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_every_markdown_link_resolves():
    spec = importlib.util.spec_from_file_location("check_links", ROOT / "tools" / "check_links.py")
    check_links = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(check_links)
    files = check_links.tracked_markdown()
    problems = [p for f in files for p in check_links.broken_links(f)]
    assert problems == [], "\n".join(problems)
