"""tools/changed_failures.py names a refusal by the words of the rotation's reason: the words it
looks for must be words the rotation writes (a reworded reason would otherwise fall silently into
"other …")."""

import ast
import importlib.util
from pathlib import Path

import omnihoming.method.rotation as rotation

REPO = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("changed_failures",
                                              REPO / "tools" / "changed_failures.py")
changed_failures = importlib.util.module_from_spec(spec)
spec.loader.exec_module(changed_failures)


def _texts():
    # the parser joins adjacent string literals, so a reason split over lines is one constant
    tree = ast.parse(Path(rotation.__file__).read_text())
    return [n.value for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and isinstance(n.value, str)]


def test_every_class_is_named_by_words_the_rotation_writes():
    texts = _texts()
    words = ([w for w, _ in changed_failures._FEATURE_REASONS]
             + [w for w, _ in changed_failures._ECHO_REASONS]
             + [o[2:] for o in changed_failures._ECHO_OPENERS])
    missing = [w for w in words if not any(w in t for t in texts)]
    assert not missing, missing


def test_an_echoes_refusal_after_a_reason_that_holds_a_semicolon():
    # "two rotations explain …" holds "; " of its own (rotation._result); the echoes' refusal
    # follows it (rotation._echo_refused)
    head = ("two rotations explain the scans about equally well (28.3° with 4.8 consistent pairs,"
            " 23.2° with 5.0; 43 % and 35 % of the range profiles agree): the scans cannot fix"
            " the rotation")
    assert changed_failures.reason_class(head) == ("two rotations alike", None)
    tail = "the range profiles lay at best 40 % of the echoes onto each other (3.0°)"
    assert changed_failures.reason_class(head + "; " + tail) == ("two rotations alike",
                                                                  "echoes lay under 50 %")
