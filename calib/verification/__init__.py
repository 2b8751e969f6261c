"""``calib verify``: measure a chart through the profile's calibration, compare, judge, report.

* :mod:`calib.verification.charts`: the named charts and ``.ti1`` files;
* :mod:`calib.verification.expected`: what each patch should look like (the profile's
  prediction, or a reference space shown colour-managed) and the RGB to send;
* :mod:`calib.verification.figures`: ΔE, white point, grey balance, gamma, contrast;
* :mod:`calib.verification.criteria`: the DisplayCAL and ISO 14861 pass/fail presets;
* :mod:`calib.verification.run`: the measurement, into a journal;
* :mod:`calib.verification.report`: :class:`VerificationReport`, its text and JSON;
* :mod:`calib.verification.html`: the self-contained HTML report.
"""
