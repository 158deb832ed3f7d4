"""Strings from a log reach a terminal, a page and a path only in a safe form."""

from dpfdi_batch.safetext import file_name, for_html, for_terminal

HOSTILE = "OSV\x1b]0;owned\x07\x1b[2J\nerror: forged\u202etxt.exe"


def test_terminal_text_has_no_raw_control_or_bidi_characters():
    out = for_terminal(HOSTILE)
    assert not any(ord(c) < 0x20 or 0x7f <= ord(c) <= 0x9f or c == "\u202e" for c in out)
    assert "\\x1b]0;owned\\x07" in out and "\\nerror: forged" in out and "\\u202e" in out


def test_html_text_is_escaped_and_free_of_controls():
    out = for_html(HOSTILE + "<script>")
    assert "<script>" not in out and "&lt;script&gt;" in out and "\x1b" not in out and "\u202e" not in out


def test_file_names_cannot_climb_or_hide():
    for bad in ("..", "../..", "/etc/passwd", ".hidden", "-rf", "a/../b", "\x00"):
        name = file_name(bad)
        assert name and "/" not in name and ".." not in name and name[0] not in ".-", (bad, name)
    assert file_name("OSV-83") == "OSV-83"


def test_markdown_text_cannot_close_a_code_span_or_break_a_line():
    from dpfdi_batch.safetext import for_markdown

    assert for_markdown("a`b\x1b[2J\u2028c\u202ed") == "a'b?[2J?c?d"
