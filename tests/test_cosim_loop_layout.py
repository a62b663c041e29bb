"""The ctypes mirrors of loop.c's structures in pamarm/cosim/loop.py (_Unit, _Failure, _Loop)
have the C layout: the same fields, each at the C offset with the C size, and the same
structure sizes, as loop.c's loop_layout reports them from the compiled loop."""

import ctypes

import pytest

from pamarm.cosim import loop

MIRRORS = {"Unit": loop._Unit, "Failure": loop._Failure, "Loop": loop._Loop}


def _c_layout():
    """{structure: (sizeof, {field: (offset, size)})} from the loop compiled as loop.py does."""
    library = loop._library()
    library.loop_layout.argtypes = [ctypes.c_int, ctypes.POINTER(ctypes.c_char_p),
                                    ctypes.POINTER(ctypes.c_char_p),
                                    ctypes.POINTER(ctypes.c_size_t), ctypes.POINTER(ctypes.c_size_t)]
    library.loop_layout.restype = ctypes.c_int
    structure, field = ctypes.c_char_p(), ctypes.c_char_p()
    offset, size = ctypes.c_size_t(), ctypes.c_size_t()
    layout = {}
    i = 0
    while library.loop_layout(i, ctypes.byref(structure), ctypes.byref(field),
                              ctypes.byref(offset), ctypes.byref(size)):
        name = structure.value.decode()
        if field.value is None:
            layout[name] = (size.value, {})
        else:
            layout[name][1][field.value.decode()] = (offset.value, size.value)
        i += 1
    return layout


@pytest.fixture(scope="module")
def c_layout():
    return _c_layout()


def test_loop_c_reports_every_mirrored_structure(c_layout):
    assert set(c_layout) == set(MIRRORS)


@pytest.mark.parametrize("name", sorted(MIRRORS))
def test_mirror_has_the_c_layout(c_layout, name):
    mirror = MIRRORS[name]
    c_size, c_fields = c_layout[name]
    python_fields = {field: (getattr(mirror, field).offset, getattr(mirror, field).size)
                     for field, _ in mirror._fields_}
    assert list(python_fields) == sorted(c_fields, key=lambda f: c_fields[f][0])   # same order
    assert python_fields == c_fields
    assert ctypes.sizeof(mirror) == c_size
