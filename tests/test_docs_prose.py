"""Every number in the prose of README.md and docs/BENCHMARKS.md is either a generated figure (inside a generator's
block or inline figure markers, which tests/test_docs_figures.py rebuilds from the committed results files and
compares) or a number the document states rather than measures (a setting, a target, a vessel's size), listed with
its words in the document's list (tests/readme_stated_numbers.txt, tests/benchmarks_stated_numbers.txt). A measured
figure typed into the prose, or a stated number whose words changed, fails here: generate it (benchmarks/*/docs.py)
or list it there. docs/BENCHMARK-NOTEBOOK.md, the dated history, is not held to this: it says its figures are not
current."""

import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
STATED = {"README.md": ROOT / "tests" / "readme_stated_numbers.txt",
          "docs/BENCHMARKS.md": ROOT / "tests" / "benchmarks_stated_numbers.txt"}
NUMBER = re.compile(r"(?<![\w.])\d+(?:\.\d+)?")
CONTEXT_WORDS = 2  # a stated number is listed with this many words either side (fewer at a sentence's edge)


def prose(text: str) -> str:
    """The text without generated blocks and inline figures, code blocks and code spans, whitespace made single."""
    text = re.sub(r"<!-- ([\w-]+):begin -->.*?<!-- \1:end -->", " ", text, flags=re.S)
    text = re.sub(r"<!-- (fig:[\w-]+) -->.*?<!-- /\1 -->", " ", text, flags=re.S)
    text = re.sub(r"```.*?```", " ", text, flags=re.S)
    text = re.sub(r"^(    |\t).*$", " ", text, flags=re.M)  # indented code
    text = re.sub(r"`[^`]*`", " ", text)
    return re.sub(r"\s+", " ", text)


def phrase_at(text: str, start: int, end: int) -> str:
    """The number at text[start:end] with CONTEXT_WORDS words either side."""
    before = text[:start].split(" ")
    after = text[end:].split(" ")
    head = " ".join(before[-(CONTEXT_WORDS + 1):])
    tail = " ".join(after[: CONTEXT_WORDS + 1])
    return (head + text[start:end] + tail).strip()


def stated_phrases(doc: str) -> list[str]:
    lines = STATED[doc].read_text().splitlines()
    return [line.strip() for line in lines if line.strip() and not line.startswith("#")]


def uncovered(text: str, phrases: list[str]) -> list[str]:
    """The numbers of `text` that no listed phrase covers, each with its words."""
    covered = []
    for p in phrases:
        covered += [(m.start(), m.end()) for m in re.finditer(re.escape(p), text)]
    return [phrase_at(text, m.start(), m.end()) for m in NUMBER.finditer(text)
            if not any(a <= m.start() and m.end() <= b for a, b in covered)]


def doc_prose(doc: str) -> str:
    return prose((ROOT / doc).read_text())


@pytest.mark.parametrize("doc", sorted(STATED))
def test_every_number_of_the_prose_is_generated_or_stated(doc):
    missing = uncovered(doc_prose(doc), stated_phrases(doc))
    assert not missing, (f"numbers in {doc}'s prose neither generated nor listed in "
                         f"{STATED[doc].relative_to(ROOT)}: {missing[:12]}")


@pytest.mark.parametrize("doc", sorted(STATED))
def test_every_listed_stated_number_is_still_in_the_document(doc):
    text = doc_prose(doc)
    gone = [p for p in stated_phrases(doc) if p not in text]
    assert not gone, f"{STATED[doc].relative_to(ROOT)} lists words no longer in {doc}'s prose: {gone[:12]}"


def test_a_measured_figure_typed_into_the_prose_is_caught():
    text = prose("The tool found <!-- fig:x -->12 of 13<!-- /fig:x --> losses; `--jobs 4`; it is 21 s late.")
    assert uncovered(text, []) == ["it is 21 s late."]
    assert uncovered(text, ["is 21 s"]) == []


if __name__ == "__main__":  # python -m tests.test_docs_prose [DOC]: the numbers neither generated nor listed
    for name in sys.argv[1:] or sorted(STATED):
        for said in dict.fromkeys(uncovered(doc_prose(name), stated_phrases(name))):
            print(f"{name}: {said}")
