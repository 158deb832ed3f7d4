"""Every number in the README's prose is either a generated figure (inside a generator's block or inline figure
markers, which tests/test_docs_figures.py rebuilds from the committed results files and compares) or a number the
README states rather than measures (a setting, a target, a vessel's size), listed with its words in
tests/readme_stated_numbers.txt. A measured figure typed into the prose, or a stated number whose words changed,
fails here: generate it (benchmarks/fdi/docs.py) or list it there."""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STATED = ROOT / "tests" / "readme_stated_numbers.txt"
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


def stated_phrases() -> list[str]:
    return [line.strip() for line in STATED.read_text().splitlines() if line.strip() and not line.startswith("#")]


def uncovered(text: str, phrases: list[str]) -> list[str]:
    """The numbers of `text` that no listed phrase covers, each with its words."""
    covered = []
    for p in phrases:
        covered += [(m.start(), m.end()) for m in re.finditer(re.escape(p), text)]
    return [phrase_at(text, m.start(), m.end()) for m in NUMBER.finditer(text)
            if not any(a <= m.start() and m.end() <= b for a, b in covered)]


def test_every_number_of_the_readme_prose_is_generated_or_stated():
    text = prose((ROOT / "README.md").read_text())
    missing = uncovered(text, stated_phrases())
    assert not missing, ("numbers in README.md's prose neither generated nor listed in "
                         f"tests/readme_stated_numbers.txt: {missing[:12]}")


def test_every_listed_stated_number_is_still_in_the_readme():
    text = prose((ROOT / "README.md").read_text())
    gone = [p for p in stated_phrases() if p not in text]
    assert not gone, f"tests/readme_stated_numbers.txt lists words no longer in README.md's prose: {gone[:12]}"


def test_a_measured_figure_typed_into_the_prose_is_caught():
    text = prose("The tool found <!-- fig:x -->12 of 13<!-- /fig:x --> losses; `--jobs 4`; it is 21 s late.")
    assert uncovered(text, []) == ["it is 21 s late."]
    assert uncovered(text, ["is 21 s"]) == []


def _numbers_in(doc, out: set[float]) -> set[float]:
    if isinstance(doc, dict):
        for v in doc.values():
            _numbers_in(v, out)
    elif isinstance(doc, list):
        for v in doc:
            _numbers_in(v, out)
    elif isinstance(doc, (int, float)) and not isinstance(doc, bool):
        out.add(float(doc))
    return out


def benchmarks_unbacked(path: Path = ROOT / "docs" / "BENCHMARKS.md") -> tuple[int, list[str]]:
    """docs/BENCHMARKS.md is not yet held to the README's rule (issue 35): the decimal figures of its paragraphs
    that cite a results file, and those of them that no number of the cited files' tables gives at their printed
    precision (as such or as a percentage), each with its words. Not a test: `python -m tests.test_docs_prose
    --benchmarks` lists what is left to generate or correct."""
    import json

    text = re.sub(r"<!-- ([\w-]+):begin -->.*?<!-- \1:end -->", " ", path.read_text(), flags=re.S)
    text = re.sub(r"```.*?```", " ", text, flags=re.S)
    total, missing = 0, []
    for para in re.split(r"\n\s*\n", text):
        files = [ROOT / "benchmarks" / "results" / f for f in sorted(set(re.findall(r"([\w.-]+\.json)", para)))]
        files = [f for f in files if f.exists()]
        if not files:
            continue
        values: set[float] = set()
        for f in files:
            doc = json.loads(f.read_text())
            _numbers_in({k: v for k, v in doc.items() if k != "cases"} if isinstance(doc, dict) else doc, values)
        body = re.sub(r"`[^`]*`", " ", para)
        for m in re.finditer(r"(?<![\w.])(\d+\.\d+)(?![\w.])", body):
            total += 1
            digits, x = len(m.group(1).split(".")[1]), float(m.group(1))
            if not any(abs(round(v, digits) - x) < 1e-9 or abs(round(100 * v, digits) - x) < 1e-9 for v in values):
                missing.append(re.sub(r"\s+", " ", body[max(0, m.start() - 60): m.end() + 20]))
    return total, missing


if __name__ == "__main__":  # python -m tests.test_docs_prose: the README's numbers neither generated nor listed
    if "--benchmarks" in sys.argv:
        total, missing = benchmarks_unbacked()
        print(f"{len(missing)} of {total} decimal figures in file-citing paragraphs not in the files they cite:")
        print("\n".join(missing))
    else:
        for said in dict.fromkeys(uncovered(prose((ROOT / "README.md").read_text()), stated_phrases())):
            print(said)
