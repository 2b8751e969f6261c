"""ArgyllCMS display measurement files: ``.ti1`` charts, ``.ti3`` readings, ``.cal`` curves.

Built on :mod:`profiles.cgats`. The files hold:

- ``.ti1`` (``CTI1``): the test chart ``dispread`` shows, ``COLOR_REP "RGB"``,
  fields ``SAMPLE_ID RGB_R RGB_G RGB_B`` (RGB on 0-100) and optionally the
  expected ``XYZ_X XYZ_Y XYZ_Z`` (white Y = 100) with ``APPROX_WHITE_POINT``.
- ``.ti3`` (``CTI3``): readings, ``DEVICE_CLASS "DISPLAY"``, ``COLOR_REP
  "RGB_XYZ"``, fields ``SAMPLE_ID RGB_R RGB_G RGB_B XYZ_X XYZ_Y XYZ_Z``. With
  ``NORMALIZED_TO_Y_100 "YES"`` the XYZ are scaled so white Y = 100 and
  ``LUMINANCE_XYZ_CDM2`` holds the absolute white in cd/m²; with ``"NO"``
  (``dispread -w``, our journal) the XYZ are absolute cd/m². A second ``CAL``
  table may hold the video LUT in effect while measuring.
- ``.cal`` (``CAL``): per-channel calibration curves, fields ``RGB_I RGB_R
  RGB_G RGB_B``, all on 0-1.

Array arguments and attributes use tristim's scales: RGB on [0, 1], absolute
XYZ in cd/m², relative XYZ with white Y = 1. The file scales (0-100) are
converted on reading and writing.

References
----------
ArgyllCMS, "File Formats" (.ti1, .ti3, .cal),
https://www.argyllcms.com/doc/File_Formats.html
"""

from __future__ import annotations

from profiles.argyll.cal import Cal, read_cal, write_cal
from profiles.argyll.journal import Ti3Journal
from profiles.argyll.lock import lock_path
from profiles.argyll.ti1 import Ti1, read_ti1, write_ti1
from profiles.argyll.ti3 import Ti3, read_ti3, write_ti3

__all__ = [
    "Ti1",
    "read_ti1",
    "write_ti1",
    "Ti3",
    "read_ti3",
    "write_ti3",
    "Ti3Journal",
    "lock_path",
    "Cal",
    "read_cal",
    "write_cal",
]
