"""The motion classifier's evaluation as text (``creature-puppet classify-eval``): the confusion
matrix with recalls, the cyclic and non-cyclic accuracy, and per protocol its heading and folds."""

from __future__ import annotations

from ..classify import NON_CYCLIC

__all__ = ["format_evaluation", "format_flight_rows", "format_fold_protocol", "format_spec_protocol", "runs_without_flight_files"]


def format_evaluation(title: str, ev) -> str:
    """``title``, the confusion matrix (``ev.format()``), the cyclic and the non-cyclic accuracy.

    Parameters
    ----------
    title : str
    ev : Evaluation — from :func:`creature_puppet.classify.evaluate_classifier` or a fold protocol.
    """
    return "\n".join([
        title,
        ev.format(),
        f"cyclic accuracy {ev.cyclic_accuracy():.3f}  (units of the cyclic clips labelled with their motion)",
        f"non-cyclic accuracy {ev.recall(NON_CYCLIC):.3f}  (units of the non-cyclic clips labelled {NON_CYCLIC})",
    ])


def format_spec_protocol(ev) -> str:
    """Protocol spec: trained on the spec's clips only (``ev.report``: ``n_samples``, ``C``,
    ``gamma_factor``, ``fit_time_s``), tested on the other labelled clips."""
    r = ev.report
    return format_evaluation(
        f"protocol spec: trained on the spec's clips only ({r['n_samples']} windows, C {r['C']:g}, gamma_factor "
        f"{r['gamma_factor']:g}, fit {r['fit_time_s']:.1f} s), tested on the {len(ev.clips)} other labelled clips", ev)


def format_fold_protocol(protocol: str, ev) -> str:
    """A fold protocol (``"clips"`` or ``"loso"``): heading, the evaluation over every fold and one
    line per fold (``ev.report``: ``folds``, ``tuning``, ``window_stride``, ``total_time_s``)."""
    r = ev.report
    w = max(len(f["group"]) for f in r["folds"])
    fold_lines = [f"  {f['group']:<{w}} {f['n_test_clips']:4d} clips {f['n_test_units']:5d} units  trained on "
                  f"{f['n_train_samples']:5d} windows of {f['n_train_clips']:3d} clips  fit {f['fit_time_s']:5.1f} s  "
                  f"cyclic {f['cyclic_accuracy']:.3f}  non-cyclic {f['non_cyclic_accuracy']:.3f}" for f in r["folds"]]
    t = r["tuning"]
    how = (f"C {t['C']:g}, gamma_factor {t['gamma_factor']:g} from the design's cross-validation"
           if t["tune"] == "design" else f"C and gamma cross-validated in each fold ({t['tune']})")
    what = ("clip folds: the labelled clips dealt into folds by class" if protocol == "clips"
            else "loso: leave one subject group out")
    return format_evaluation(
        f"protocol {what} ({len(r['folds'])} folds, {len(ev.clips)} clips; training "
        f"windows of the other clips one every {r['window_stride']} frames; {how}; {r['total_time_s']:.0f} s)", ev) \
        + "\nper fold (test group):\n" + "\n".join(fold_lines)


def runs_without_flight_files(ev, data_root) -> set[str]:
    """The clips of ``ev`` with truth ``run`` and no flight phase of their own (airborne fraction
    below :data:`~creature_puppet.evaluation.recognition.NO_FLIGHT`)."""
    from ..classify import airborne_fraction
    from ..io.assets import resolve
    from ..io.performer import read_performer
    from .recognition import NO_FLIGHT

    out = set()
    for c in ev.clips:
        if c["truth"] == "run" and airborne_fraction(read_performer(resolve(str(c["file"]), data_root))) < NO_FLIGHT:
            out.add(str(c["file"]))
    return out


def format_flight_rows(ev, data_root) -> str:
    """Two rows beside a protocol's totals: the runs without a flight phase on their own (acted
    runs at walking speed: what their units are labelled), and the cyclic accuracy without them."""
    flat = runs_without_flight_files(ev, data_root)
    if not flat:
        return "runs without a flight phase: none among the test clips"
    sub = ev.subset(lambda c: str(c["file"]) in flat)
    rest = ev.subset(lambda c: str(c["file"]) not in flat)
    row = sub.confusion[sub.truths.index("run")]
    got = ", ".join(f"{c} {n}" for c, n in zip(sub.classes, row, strict=True))
    return (f"runs without a flight phase ({len(flat)} clips, {row.sum()} units): labelled {got}\n"
            f"cyclic accuracy without them {rest.cyclic_accuracy():.3f}, non-cyclic {rest.recall(NON_CYCLIC):.3f}")
