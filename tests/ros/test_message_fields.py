"""float64[] message fields filled from numpy: the values and their order, element by element."""
import array

import numpy as np
import pytest

from ersfd_rig.ros.message_fields import as_numpy, float_array


@pytest.mark.parametrize("values", [
    np.arange(12.0).reshape(3, 4) * 0.1,                 # a (channels, samples) block, row-major
    np.arange(24.0).reshape(4, 6)[:, ::2],               # a strided view
    np.asfortranarray(np.arange(6.0).reshape(2, 3)),     # column-major storage, row-major order expected
    np.arange(5, dtype=np.float32) / 3,                  # another dtype
    [1.5, -2.0, 1e-300],                                 # a list
    (),                                                  # empty (a lost keyphasor's angles)
])
def test_float_array_holds_the_values_in_row_major_order(values):
    expected = array.array("d", [float(v) for v in np.asarray(values, dtype=np.float64).ravel(order="C")])
    got = float_array(values)
    assert got.typecode == "d" and got == expected
    np.testing.assert_array_equal(as_numpy(got), np.asarray(expected))
