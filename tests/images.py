"""The comparison of two renders of one scene that the tests share: ids equal at 99.9 % of the pixels, the
colour within 2/255 in every channel at 99.5 %, and (``depth``) the depth of every hit within 1e-3."""

import numpy as np


def assert_same_image(a, b, depth: bool = False) -> None:
    assert (a.ids == b.ids).mean() >= 0.999
    close = np.all(np.abs(a.color.astype(int) - b.color.astype(int)) <= 2, axis=-1)
    assert close.mean() >= 0.995
    if depth:
        hit = a.ids >= 0
        assert np.allclose(a.depth[hit], b.depth[hit], rtol=1e-3, atol=1e-3)
