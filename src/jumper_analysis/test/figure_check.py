"""What the tests check of a figure the design tools or the demo write (tests/test_demo.py too)."""


def assert_figure(path, min_size=(400, 300)):
    """A real plot: a PNG that Pillow decodes, at least ``min_size`` pixels, with ink
    (pixels away from the background colour) in the middle 40 % x 40 % of the image, where
    only data is drawn: matplotlib's empty axes has none there (measured 0 %), a single
    diagonal line 1.7 %, the report's figures 2.5-10 %."""
    import numpy as np
    from PIL import Image
    with Image.open(path) as im:
        assert im.format == 'PNG', path
        assert im.size[0] >= min_size[0] and im.size[1] >= min_size[1], (path, im.size)
        a = np.asarray(im.convert('RGB')).astype(int)
    h, w, _ = a.shape
    ink = np.any(np.abs(a - a[0, 0]) > 30, axis=2)
    assert 0.01 < ink.mean() < 0.6, (path, ink.mean())
    middle = ink[int(0.3 * h):int(0.7 * h), int(0.3 * w):int(0.7 * w)]
    assert middle.mean() > 0.005, (path, middle.mean())
