"""The fixed plan follows the early additivity check: it grows for the LUT when needed."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from calib.calibrate import measure
from calib.errors import CalibError
from calib.patches import (
    CALIBRATING_LUT_PLAN_FIT_PATCHES,
    LUT_PLAN_FIT_PATCHES,
    MILD_LUT_PLAN_FIT_PATCHES,
    PlanSpec,
    grow_plan_for_lut,
    make_plan,
)
from calib.specs import RunSpecs, run_specs
from profiles.argyll import read_ti3

SMALL = {"grey_steps": 3, "ramp_steps": 2, "verify": 8}


def settings_for(tmp_path: Path, preset: str, **extra) -> RunSpecs:
    options = {"output": tmp_path / "d.icc", "preset": preset, "settle_time_s": 0.3} | SMALL
    return run_specs(**(options | extra))


def test_grow_plan_continues_the_sobol_sequence_after_the_verification_set() -> None:
    spec = PlanSpec(space_filling=16, verification=8, grow_for_lut=True)
    plan = make_plan(spec)
    assert grow_plan_for_lut(plan, None) is plan  # not known yet: as is
    assert grow_plan_for_lut(plan, 0.03) is plan  # additive within the tolerance
    mild = grow_plan_for_lut(plan, 0.05)  # mild crosstalk: fewer patches
    assert int(mild.mask("fit").sum()) == MILD_LUT_PLAN_FIT_PATCHES
    assert grow_plan_for_lut(plan, 0.0999).RGB.shape == mild.RGB.shape
    grown = grow_plan_for_lut(plan, 0.10)
    assert int(grown.mask("fit").sum()) == LUT_PLAN_FIT_PATCHES
    assert np.array_equal(grown.RGB[: len(plan)], plan.RGB) and grown.roles[-1] == "fit"
    longer = make_plan(PlanSpec(space_filling=16 + len(grown) - len(plan), verification=8))
    sobol = longer.RGB[longer.mask("fit")][-(len(grown) - len(plan)) - 1 : -1]
    assert np.allclose(grown.RGB[len(plan) :], sobol)  # the same sequence, continued
    assert grow_plan_for_lut(grown, 0.33) is grown  # once
    assert np.array_equal(grown.RGB[: len(mild)], mild.RGB)  # the mild growth's start
    fixed = make_plan(PlanSpec(space_filling=16, verification=8))  # --patches given
    assert grow_plan_for_lut(fixed, 0.33) is fixed


def test_a_non_additive_display_gets_the_patches_its_lut_needs(tmp_path: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        woled = measure(settings_for(tmp_path, "woled"))
    assert int(woled.plan.mask("fit").sum()) == LUT_PLAN_FIT_PATCHES
    assert woled.measured == len(woled.plan) == LUT_PLAN_FIT_PATCHES + 8
    assert len(read_ti3(tmp_path / "d.journal.ti3").sample_ids) == len(woled.plan)
    (tmp_path / "ips").mkdir()
    ips = measure(settings_for(tmp_path / "ips", "ips"))
    assert len(ips.plan) == len(make_plan(settings_for(tmp_path, "ips").plan.plan_spec()))
    (tmp_path / "k").mkdir()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        kept = measure(settings_for(tmp_path / "k", "woled", patches=16))
    assert int(kept.plan.mask("fit").sum()) < LUT_PLAN_FIT_PATCHES  # --patches: as asked


def test_a_grown_plan_resumes(tmp_path: Path) -> None:
    base = len(make_plan(settings_for(tmp_path, "woled").plan.plan_spec()))
    stop_after = base + 10  # inside the growth
    with pytest.raises(CalibError, match="Resume with"):
        measure(settings_for(tmp_path, "woled", sim_stop_after=stop_after))
    journal = tmp_path / "d.journal.ti3"
    assert len(read_ti3(journal, allow_incomplete=True).sample_ids) == stop_after
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        resumed = measure(run_specs(output=tmp_path / "d.icc", resume=journal))
    assert resumed.from_journal == stop_after
    assert int(resumed.plan.mask("fit").sum()) == LUT_PLAN_FIT_PATCHES
    assert resumed.measured == len(resumed.plan) - stop_after


def test_a_calibrating_run_grows_the_lut_plan_less() -> None:
    from calib.model.lut import LUT_FEW_PATCHES
    from calib.specs import PlanChoice

    profiling, calibrating = (PlanChoice().plan_spec(calibrating=c) for c in (False, True))
    assert profiling.lut_fit_patches is None
    assert calibrating.lut_fit_patches == CALIBRATING_LUT_PLAN_FIT_PATCHES
    for mixing_error, full, capped in (
        (0.33, LUT_PLAN_FIT_PATCHES, CALIBRATING_LUT_PLAN_FIT_PATCHES),  # a WOLED's
        (0.05, MILD_LUT_PLAN_FIT_PATCHES, MILD_LUT_PLAN_FIT_PATCHES),  # mild crosstalk
    ):
        plans = [grow_plan_for_lut(make_plan(s), mixing_error) for s in (profiling, calibrating)]
        assert [int(p.mask("fit").sum()) for p in plans] == [full, capped]
    # the capped plan is still as many distinct colours as the LUT fit asks for
    grown = grow_plan_for_lut(make_plan(calibrating), 0.33)
    distinct = np.unique(grown.RGB[grown.mask("fit")], axis=0)
    assert len(distinct) >= LUT_FEW_PATCHES > MILD_LUT_PLAN_FIT_PATCHES
    # a journal written before the cap resumes as it was planned
    old = json.loads(calibrating.to_json())
    del old["lut_fit_patches"]
    assert PlanSpec.from_json(json.dumps(old)).lut_fit_patches is None


def _journal_with_setup(tmp_path: Path, edit) -> Path:
    """An interrupted run's journal whose TRISTIM_SETUP JSON ``edit`` rewrites."""
    import json

    with pytest.raises(CalibError, match="Resume with"):
        measure(settings_for(tmp_path, "ips", sim_stop_after=5))
    journal = tmp_path / "d.journal.ti3"
    text = journal.read_text()
    start = text.index("BEGIN_TRISTIM_SETUP\n") + len("BEGIN_TRISTIM_SETUP\n")
    end = text.index("\nEND_TRISTIM_SETUP", start)
    setup = edit(json.loads(text[start:end]))
    journal.write_text(text[:start] + json.dumps(setup) + text[end:])
    return journal


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda s: s | {"output": "/etc/x.icc"}, "keys no tristim run writes \\(output\\)"),
        (lambda s: s | {"model": "lut"}, "keys no tristim run writes \\(model\\)"),
        (lambda s: s | {"seed": "3"}, 'TRISTIM_SETUP seed is "3", not a int'),
        (lambda s: s | {"bit_depth": None}, "TRISTIM_SETUP bit_depth is null"),
        (
            lambda s: s | {"settle_model": {"update_delay_z": 0.1}},
            "settle_model must have the numbers",
        ),
    ],
)
def test_a_journal_whose_setup_was_tampered_with_is_refused_in_one_line(
    tmp_path: Path, edit, message: str
) -> None:
    journal = _journal_with_setup(tmp_path, edit)
    with pytest.raises(CalibError, match=message) as raised:
        measure(run_specs(output=tmp_path / "d.icc", resume=journal))
    assert str(journal) in str(raised.value) and "\n" not in str(raised.value)
