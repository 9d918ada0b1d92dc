"""`biped.extras.require`: an optional package imported, or one line saying which extra to install."""

from pathlib import Path

import pytest

from biped.extras import require


def test_an_installed_module_is_imported() -> None:
    assert require("json.decoder", "none", "this test").__name__ == "json.decoder"


def test_a_missing_package_names_its_extra() -> None:
    with pytest.raises(ModuleNotFoundError, match=r"^this test needs the gym extra: pip install 'biped-lab\[gym\]'$"):
        require("no_such_package_here.sub", "gym", "this test")


def test_a_dependency_missing_under_an_installed_package_is_its_own_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "installed_here").mkdir()
    (tmp_path / "installed_here" / "__init__.py").write_text("import its_missing_dependency\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ModuleNotFoundError, match="its_missing_dependency"):
        require("installed_here", "gym", "this test")
