"""The one registry type: registration, duplicates, did-you-mean lookups, listings, lazy sources."""

from __future__ import annotations

import sys
import textwrap

import pytest

from surfacedisplay.errors import InputError
from surfacedisplay.registry import Registry, first_doc_line, import_modules


def test_register_directly_and_as_a_decorator():
    shapes: Registry[object] = Registry("shape")

    @shapes.register("square", sides=4)
    def square(size_m):
        """Area of a square.

        Longer text that is not the description.
        """
        return size_m**2

    assert square(3.0) == 9.0  # the decorator gives the function back
    circle = shapes.register("circle", lambda r: 3.0 * r * r, description="area of a circle")
    assert circle(1.0) == 3.0
    assert shapes.get("square") is square
    entry = shapes.entry("square")
    assert (entry.name, entry.description, dict(entry.meta)) == ("square", "Area of a square.", {"sides": 4})
    assert entry.origin.endswith("test_register_directly_and_as_a_decorator.<locals>.square")
    assert shapes.entry("circle").description == "area of a circle"
    with pytest.raises(TypeError):
        entry.meta["sides"] = 5  # read-only metadata


def test_a_taken_name_is_refused_unless_replaced():
    shapes: Registry[object] = Registry("shape")

    def first():
        pass

    def second():
        pass

    shapes.register("square", first)
    shapes.register("square", first)  # the same object again changes nothing
    with pytest.raises(InputError, match=r"^shape 'square' is already registered \(.*first\); pass replace=True"):
        shapes.register("square", second)
    assert shapes.get("square") is first
    shapes.register("square", second, replace=True)
    assert shapes.get("square") is second


@pytest.mark.parametrize("name", ["", "two words", "1st", "_private", "dash-ed", None])
def test_malformed_names_are_refused(name):
    with pytest.raises(InputError, match="must start with a letter"):
        Registry("shape").register(name, object())


def test_unknown_names_give_one_line_with_the_closest_and_the_known():
    shapes: Registry[int] = Registry("shape")
    for name in ("square", "circle", "triangle"):
        shapes.register(name, len(name))
    with pytest.raises(InputError) as info:
        shapes.get("sqare")
    assert str(info.value) == "unknown shape 'sqare' (did you mean 'square'?); known: circle, square, triangle"
    assert info.value.exit_code == 2
    with pytest.raises(InputError, match=r"^unknown shape 'hexagon'; known: circle, square, triangle$"):
        shapes.get("hexagon")
    with pytest.raises(InputError, match=r"^unknown shape None; known"):
        shapes.get(None)
    with pytest.raises(InputError, match=r"^unknown shape \['square'\]"):
        shapes.get(["square"])  # unhashable input from a file is an input error too
    with pytest.raises(InputError, match="known: none"):
        Registry("shape").get("square")


def test_listings_for_help_argparse_and_json_schema():
    shapes: Registry[int] = Registry("shape")
    shapes.register("triangle", 3, description="three sides")
    shapes.register("square", 4, description="four sides")
    shapes.register("dot", 0)
    assert shapes.names() == ["dot", "square", "triangle"] == list(shapes) == shapes.enum()
    assert shapes.choices == ("dot", "square", "triangle")
    assert shapes.items() == [("dot", 0), ("square", 4), ("triangle", 3)]
    assert [entry.obj for entry in shapes.entries()] == [0, 4, 3]
    assert len(shapes) == 3 and "square" in shapes and "hexagon" not in shapes and None not in shapes
    assert shapes.help_text() == "shapes:\n  dot\n  square    four sides\n  triangle  three sides"
    assert shapes.help_text("known:").splitlines()[0] == "known:"
    assert Registry("shape").help_text() == "shapes:"


def test_first_doc_line_skips_instances():
    class Thing:
        """A thing.

        More.
        """

    assert first_doc_line(Thing) == "A thing."
    assert first_doc_line(Thing()) == ""
    assert first_doc_line(lambda: None) == ""


@pytest.fixture
def plugin_path(tmp_path, monkeypatch):
    """A package on sys.path, and a fake installed distribution whose entry points name it."""

    def make(package: str, modules: dict[str, str], entry_points: str = "") -> None:
        root = tmp_path / package
        root.mkdir()
        (root / "__init__.py").write_text("")
        for name, text in modules.items():
            (root / f"{name}.py").write_text(textwrap.dedent(text))
        if entry_points:
            info = tmp_path / "fake_plugin-1.0.dist-info"
            info.mkdir()
            (info / "METADATA").write_text("Metadata-Version: 2.1\nName: fake-plugin\nVersion: 1.0\n")
            (info / "entry_points.txt").write_text(textwrap.dedent(entry_points))

    monkeypatch.syspath_prepend(str(tmp_path))
    yield make
    for name in [m for m in sys.modules if m.startswith("fake_")]:
        del sys.modules[name]


def test_entry_points_are_loaded_on_the_first_lookup(plugin_path):
    plugin_path(
        "fake_presenters",
        {"glow": '''
            def factory(settings):
                """A glowing presenter."""
                return ("glow", dict(settings))
        '''},
        """
        [fake.test.presenters]
        glow = fake_presenters.glow:factory
        """,
    )
    presenters: Registry[object] = Registry("presenter kind", entry_point_group="fake.test.presenters")
    presenters.register("simulated", lambda settings: "simulated")
    assert "fake_presenters.glow" not in sys.modules  # nothing is loaded when the registry is made
    assert presenters.names() == ["glow", "simulated"]
    assert presenters.get("glow")({"a": 1}) == ("glow", {"a": 1})
    entry = presenters.entry("glow")
    assert entry.description == "A glowing presenter."
    assert entry.origin == "entry point fake_presenters.glow:factory"
    assert presenters.names() == ["glow", "simulated"]  # loaded once


def test_an_entry_point_may_not_take_a_registered_name(plugin_path):
    plugin_path("fake_clash", {"one": "def factory(settings):\n    return 1\n"},
                "[fake.test.clash]\nsimulated = fake_clash.one:factory\n")
    presenters: Registry[object] = Registry("presenter kind", entry_point_group="fake.test.clash")
    presenters.register("simulated", lambda settings: "simulated")
    with pytest.raises(InputError, match="'simulated' is already registered"):
        presenters.get("simulated")


def test_a_package_is_imported_on_the_first_lookup(plugin_path):
    plugin_path(
        "fake_shapes",
        {
            "registry": (
                "from surfacedisplay.registry import Registry\nSHAPES = Registry('shape', package='fake_shapes')\n"
            ),
            "square": "from fake_shapes.registry import SHAPES\nSHAPES.register('square', 4)\n",
            "triangle": "from fake_shapes.registry import SHAPES\nSHAPES.register('triangle', 3)\n",
            "_hidden": "raise RuntimeError('private modules are not imported')\n",
        },
    )
    from fake_shapes.registry import SHAPES

    assert "fake_shapes.square" not in sys.modules
    assert SHAPES.get("triangle") == 3 and SHAPES.names() == ["square", "triangle"]
    assert [m.__name__ for m in import_modules("fake_shapes")] == ["fake_shapes.registry", "fake_shapes.square",
                                                                   "fake_shapes.triangle"]


def test_a_failed_load_is_tried_again(plugin_path):
    plugin_path("fake_broken", {"bad": "raise ImportError('missing dependency')\n"})
    broken: Registry[int] = Registry("shape", package="fake_broken")
    with pytest.raises(ImportError, match="missing dependency"):
        broken.names()
    with pytest.raises(ImportError, match="missing dependency"):
        broken.names()  # not silently half loaded
