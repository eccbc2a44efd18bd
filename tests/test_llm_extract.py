"""Code extraction from messy LLM replies."""
import ast

import pytest

from torchrl_rlingua.llm.extract import NoCodeError, extract_code

F = "```"
CASES = {
    "fenced_with_prose": f"Sure! Here it is:\n\n{F}python\nimport numpy as np\n\ndef controller(a):\n    return a\n{F}\n\nIt moves.",
    "constants_in_separate_block": f"Constants:\n{F}python\nK = 2\n{F}\nand the function:\n{F}python\ndef controller(a):\n    return K * a\n{F}",
    "old_and_revised": f"Old:\n{F}python\ndef controller(a):\n    return a\n{F}\nRevised:\n{F}python\ndef controller(a):\n    return 2 * a\n{F}",
    "no_fence": "Here is my code:\nimport numpy as np\ndef controller(a):\n    x = a\n\n    return x\nThis code moves the arm.",
    "unterminated_fence": f"{F}python\ndef controller(a):\n    return a\n",
    "crlf_and_tabs": f"{F}Python\r\ndef controller(a):\r\n\treturn a\r\n{F}",
    "indented_fence_in_list": f"1. The code:\n   {F}python\n   def controller(a):\n       return a\n   {F}\n",
    "tilde_fence": "~~~py\ndef controller(a):\n    return a\n~~~",
    "other_language_block_first": f"{F}bash\npip install numpy\n{F}\n{F}\ndef controller(a):\n    return a\n{F}",
    "prose_inside_fence_tail": f"{F}python\ndef controller(a):\n    return a\nThis returns a.\n{F}",
    "main_guard_kept_for_sandbox": f"{F}python\ndef controller(a):\n    return a\n\nif __name__ == '__main__':\n    print(controller(1))\n{F}",
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_extracts_parseable_code(name):
    code = extract_code(CASES[name])
    tree = ast.parse(code)
    assert any(isinstance(n, ast.FunctionDef) and n.name == "controller" for n in tree.body)
    assert "Sure" not in code and "This code" not in code and "pip install" not in code


def test_picks_the_revised_version_and_joins_constants():
    assert "2 * a" in extract_code(CASES["old_and_revised"])
    code = extract_code(CASES["constants_in_separate_block"])
    assert "K = 2" in code and "K * a" in code


def test_extracted_code_compiles_in_the_sandbox():
    from torchrl_rlingua.llm import compile_controller

    for name in ("fenced_with_prose", "no_fence", "main_guard_kept_for_sandbox"):
        fn = compile_controller(extract_code(CASES[name]))
        assert fn(3.0) == 3.0


@pytest.mark.parametrize("reply,match", [
    ("I cannot help with that.", "no Python code"),
    ("", "empty"),
    (f"{F}python\ndef foo(a):\n    return a\n{F}", "no function named 'controller'"),
    (f"{F}python\ndef controller(a)\n    return a\n{F}", "not valid Python"),
])
def test_no_code_is_a_clear_error(reply, match):
    with pytest.raises(NoCodeError, match=match):
        extract_code(reply)


def test_other_entry_name():
    assert "def policy" in extract_code(f"{F}python\ndef policy(x):\n    return x\n{F}", entry="policy")
