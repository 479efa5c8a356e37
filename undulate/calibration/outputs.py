"""What a calibration run leaves besides its tables: the calibrated config files of the
best alternative (``configs/``: substrate, material, actuation and body files with the fitted
values, each with a provenance block) and the one-screen summary.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from undulate import config as cfg
from undulate import storage
from undulate.calibration.choice import Effort, HeldOut, Search
from undulate.calibration.fit import FitResult
from undulate.calibration.problem import Request, SimulationEvaluator, Spec
from undulate.config.assign import value_text
from undulate.errors import ConfigError


def choice_label(choice: dict[str, Any]) -> str:
    """``path=value, ...``; a long list or mapping (a contact layout, say) by its length and
    a digest of its text, so that two such alternatives stay apart in a table."""
    return ", ".join(f"{k}={_value_label(v)}" for k, v in choice.items()) or "(single model)"


def _value_label(value: Any) -> str:
    if not isinstance(value, (list, dict)):
        return str(value)
    text = value_text(value)
    if len(text) <= 24:
        return text
    kind = "list" if isinstance(value, list) else "mapping"
    return f"<{kind} of {len(value)} #{hashlib.sha256(text.encode()).hexdigest()[:6]}>"


# ------------------------------------------------------------------ calibrated config files
def _fitted_experiment(
    result: FitResult, evaluator: SimulationEvaluator, spec: Spec
) -> cfg.Experiment:
    assigned = tuple(
        (p, float(v))
        for p, v in zip(result.problem.parameters, result.values)
        if p.applies_to(spec)
    )
    return evaluator.build(Request(spec=spec, assignments=assigned))


def _tag(doc: dict[str, Any], rest: str) -> None:
    """Mark the value at ``rest`` (a path inside one config file) as fitted."""
    head = rest.split(".")[0]
    if head in ("normal", "tangential") and isinstance(doc.get(head), dict):
        doc[head]["source"] = "fitted"
    elif f"{head}_source" in doc:
        doc[f"{head}_source"] = "fitted"
    else:
        doc.setdefault("provenance", {}).setdefault("values", {})[rest] = "fitted"


CONTACT_FIELDS = ("contacts", "link_contacts")  # lists of contacts, each with its own source


def _tag_in_section(doc: dict[str, Any], rest: str) -> None:
    """Mark the value at ``rest`` (a path inside an actuation or body file) as fitted: a
    contact's coordinate by the contact's own ``source`` (every contact a ``*`` reaches),
    anything else in the file's ``provenance.values``."""
    head, _, tail = rest.partition(".")
    if head in CONTACT_FIELDS and isinstance(doc.get(head), list):
        for contact in _contacts_at(doc[head], tail.split(".")[:-1]):
            contact["source"] = "fitted"
        return
    doc.setdefault("provenance", {}).setdefault("values", {})[rest] = "fitted"


def _contacts_at(node: Any, indices: list[str]) -> list[dict[str, Any]]:
    """The contacts (mappings) under ``node`` that the list indices (``*`` for all) reach."""
    if isinstance(node, dict):
        return [node]
    if not indices:
        return [c for item in node for c in _contacts_at(item, [])]
    first, rest = indices[0], indices[1:]
    items = node if first == "*" else [node[int(first)]]
    return [c for item in items for c in _contacts_at(item, rest)]


def _add_uncertainty(doc: dict[str, Any], rest: str, se: float) -> None:
    """Record the standard error of the fitted value at ``rest`` (a path inside one config
    file) in the ``uncertainty`` map beside it (infinite: left out)."""
    if not math.isfinite(se):
        return
    head, _, field = rest.partition(".")
    target = doc[head] if head in ("normal", "tangential") and field else doc
    key = field if target is not doc else rest
    target["uncertainty"] = {**(target.get("uncertainty") or {}), key: float(f"{se:.3g}")}


def _provenance(
    doc: dict[str, Any],
    *,
    targets_path: str,
    sha256: str,
    command: str,
    note: str,
    stats: dict[str, float],
) -> dict[str, Any]:
    prov = dict(doc.get("provenance") or {})
    prov.update(
        source="fitted",
        data_file=targets_path,
        data_sha256=sha256,
        created_by=command,
        note=note,
        fit_statistics=stats,
    )
    doc["provenance"] = prov
    return doc


_MODELS = {
    "substrates": "Substrate",
    "materials": "Material",
    "actuation": "Actuation",
    "body": "Body",
}


def _write_config(path: Path, doc: dict[str, Any], header: str) -> Path:
    """Write a calibrated file whose ``provenance.source`` is the least certain of its values
    (``estimated`` while it still holds estimates, else ``fitted``), validated first."""
    model = getattr(cfg, _MODELS[path.parent.name])
    obj = cfg.validate(model, doc, source=f"({path.name})")
    if "estimated" in cfg.value_sources(obj).values():
        doc["provenance"]["source"] = "estimated"
    cfg.validate(model, doc, source=f"({path.name})")
    return storage.write_yaml(path, doc, header=header)


def _touches(problem: Any, choice: dict[str, Any], prefix: str) -> bool:
    """Whether the fit (its parameters or its alternative) sets values under ``prefix``."""
    damping = prefix == "joints." and any(
        p.specimen_inertia_kg_m2 is not None for p in problem.parameters
    )
    by_path = any(x.startswith(prefix) for p in problem.parameters for x in p.paths)
    # a choice of a whole section (``body: [default, wheels]``) touches it too
    chosen = any(k.startswith(prefix) or k == prefix.rstrip(".") for k in choice)
    return damping or by_path or chosen


def check_calibrated_files(problem: Any, choice: dict[str, Any]) -> dict[str, str]:
    """The calibrated substrate file of each substrate of the observations (``<stem>.yaml``);
    two substrates with one file name are refused before any run (one would overwrite the
    other's calibrated file)."""
    files: dict[str, str] = {}
    for name in dict.fromkeys(s.substrate for s in problem.specs):
        files[name] = f"{Path(name).stem}.yaml"
    if _touches(problem, choice, "substrate."):
        by_file: dict[str, list[str]] = {}
        for name, file in files.items():
            by_file.setdefault(file, []).append(name)
        clash = next((names for names in by_file.values() if len(names) > 1), None)
        if clash:
            raise ConfigError(
                f"observations: substrates {' and '.join(map(repr, clash))} would both be "
                f"calibrated into configs/substrates/{files[clash[0]]}; give the files "
                "different names"
            )
    return files


def write_calibrated_configs(
    folder: Path,
    result: FitResult,
    evaluator: SimulationEvaluator,
    *,
    targets_path: str,
    sha256: str,
    command: str,
    choice: dict[str, Any],
) -> list[Path]:
    """Substrate, material, actuation and body files with the fitted values, each with a
    provenance block (targets file, sha256, command). They plug into ``simulate`` and the
    sweeps (``--set substrate=<folder>/substrates/cardboard.yaml``)."""
    problem = result.problem
    info = result.information()
    stats = {"chi2": info["chi2"], "dof": info["dof"], "n_residuals": float(result.n_residuals)}
    fitted = {f"{p.name}": float(v) for p, v in zip(problem.parameters, result.values)}
    note = (
        f"fitted by undulate calibrate to {Path(targets_path).name} "
        f"({choice_label(choice)}): " + ", ".join(f"{k}={v:.6g}" for k, v in fitted.items())
    )
    kw = {
        "targets_path": targets_path,
        "sha256": sha256,
        "command": command,
        "note": note,
        "stats": stats,
    }
    written: list[Path] = []
    paths_of = [(p, list(p.paths)) for p in problem.parameters]

    def plain(spec: Spec) -> Spec:
        # a calibrated file is the experiment with the fitted values and the chosen
        # alternatives, never with one observation's own `set:` (its omega, say)
        return Spec(spec.substrate, spec.joints, Spec.frozen(choice))  # values as text

    se_of = {
        p.name: float(se) for p, se in zip(problem.parameters, result.uncertainty.standard_errors)
    }

    def touches(prefix: str) -> bool:
        return _touches(problem, choice, prefix)

    substrates = check_calibrated_files(problem, choice)
    if touches("substrate."):
        for name in substrates:
            spec = plain(next(s for s in problem.specs if s.substrate == name))
            doc = _fitted_experiment(result, evaluator, spec).model_dump(mode="json")["substrate"]
            for p, ps in paths_of:
                if p.applies_to(spec):
                    for x in ps:
                        if x.startswith("substrate."):
                            _tag(doc, x.removeprefix("substrate."))
                            _add_uncertainty(doc, x.removeprefix("substrate."), se_of[p.name])
            path = folder / "substrates" / substrates[name]
            written.append(
                _write_config(
                    path, _provenance(doc, **kw), header=f"Calibrated substrate {name}: {note}"
                )
            )
    spec0 = plain(problem.specs[0])
    if touches("joints."):
        n = len(spec0.joints)
        for mat in cfg.shipped_names("materials"):
            spec = Spec(spec0.substrate, (mat,) * n, spec0.overrides)  # the choice only
            doc = _fitted_experiment(result, evaluator, spec).model_dump(mode="json")["joints"][0]
            for p, ps in paths_of:
                if p.specimen_inertia_kg_m2 is not None:
                    doc["damping_source"] = "fitted"
                    # b = 2 zeta sqrt(k I): the standard error scales with it
                    b_per_zeta = 2.0 * math.sqrt(
                        doc["stiffness_N_m_per_rad"] * p.specimen_inertia_kg_m2
                    )
                    _add_uncertainty(doc, "damping_N_m_s_per_rad", se_of[p.name] * b_per_zeta)
                for x in ps:
                    if x.startswith("joints."):
                        _tag(doc, x.split(".", 2)[2])
            path = folder / "materials" / f"{mat}.yaml"
            written.append(
                _write_config(
                    path, _provenance(doc, **kw), header=f"Calibrated material {mat}: {note}"
                )
            )
    for kind, prefix in (("actuation", "actuation."), ("body", "body.")):
        if touches(prefix):
            doc = _fitted_experiment(result, evaluator, spec0).model_dump(mode="json")[kind]
            for _, ps in paths_of:
                for x in ps:
                    if x.startswith(prefix):
                        _tag_in_section(doc, x.removeprefix(prefix))
            for k in choice:
                # a chosen contact layout keeps the tags it was given; any other chosen value
                # is tagged as the fit's
                if k.startswith(prefix) and k.removeprefix(prefix) not in CONTACT_FIELDS:
                    _tag_in_section(doc, k.removeprefix(prefix))
            path = folder / kind / "default.yaml"
            written.append(
                _write_config(path, _provenance(doc, **kw), header=f"Calibrated {kind}: {note}")
            )
    return written


# ------------------------------------------------------------------ summary
def _fmt(x: float | None) -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return f"{x:.4g}"


VERDICT_LETTERS = {"holds": "h", "fails": "f", "inconclusive": "i", "no data": "-"}


def held_out_lines(
    fits: Sequence[tuple[dict[str, Any], FitResult]],
    held_out: Sequence[HeldOut],
    mode: str,
) -> list[str]:
    """Per alternative: how many held-out claims hold before and after its fit, the ones it
    loses and gains; a fit that improves its targets while losing claims says so."""
    lines = [
        f"held-out claims ({mode}: the report's claims the targets do not encode), "
        "holding at the initial values -> at the fit:"
    ]
    for i, ((choice, _), held) in enumerate(zip(fits, held_out)):
        before, after, n = held.counts()
        line = f"  ({i + 1}) {choice_label(choice)}: {before} -> {after} of {n}"
        if held.gained:
            line += f"; gains {', '.join(held.gained)}"
        if held.lost:
            line += f"; loses {', '.join(held.lost)}"
        lines.append(line)
    claims = list(dict.fromkeys(c.claim for h in held_out for c in h.changes))
    if claims:
        w = max(len(c) for c in claims)
        lines.append(
            f"  {'claim':<{w}} "
            + " ".join(f"{f'({i + 1})':>5}" for i in range(len(held_out)))
            + "   before>after: h holds, f fails, i inconclusive, - no data"
        )
        for claim in claims:
            cells = []
            for held in held_out:
                change = next((c for c in held.changes if c.claim == claim), None)
                cells.append(
                    f"{VERDICT_LETTERS[change.before]}>{VERDICT_LETTERS[change.after]}"
                    if change
                    else ""
                )
            lines.append(f"  {claim:<{w}} " + " ".join(f"{c:>5}" for c in cells))
    for (choice, r), held in zip(fits, held_out):
        cost = r.information()["cost"]  # at the estimate the claims were judged at
        if held.lost and cost < 0.5 * r.chi2_initial:
            changes = {c.claim: c for c in held.changes}
            lost = "; ".join(
                f"{k} ({changes[k].before} -> {changes[k].after}: ours "
                f"{_shown(changes[k].ours_before)} -> {_shown(changes[k].ours_after)})"
                for k in held.lost
            )
            lines.append(
                f"HELD-OUT CLAIMS LOST: {choice_label(choice)} improves its targets (cost "
                f"{0.5 * r.chi2_initial:.4g} -> {cost:.4g}) while losing {lost}"
            )
    return lines


def _shown(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def format_summary(
    fits: list[tuple[dict[str, Any], FitResult]],
    best: int,
    wall: float,
    n_runs: int,
    n_points: int,
    run_dir: Path,
    written: list[Path],
    n_computed: int = 0,
    *,
    searches: Sequence[Search] | None = None,
    extra: Effort | None = None,
    equal_search: str = "",
    held_out: Sequence[HeldOut] | None = None,
    held_out_mode: str = "none",
    notes: Sequence[str] = (),
    rule: str = "",
) -> str:
    """The one-screen summary: alternatives side by side (each at the end of its equal
    search, with the evaluations and runs it used, and its held-out claims before and after),
    then the best one's estimates."""
    lines = [f"calibration: {run_dir}"]
    w = min(72, max([32, *(len(choice_label(c)) for c, _ in fits)]))
    lines.append(
        f"{'alternative':<{w}} {'k':>3} {'n':>4} {'cost0':>10} {'cost':>10} {'AICc':>10} "
        f"{'BIC':>10} {'evals':>6} {'runs':>7} {'new':>7}"
    )
    for i, (choice, r) in enumerate(fits):
        info = searches[i].information if searches else r.information()
        effort = searches[i].effort if searches else Effort(len(r.evaluations))
        mark = " *" if i == best else ""
        lines.append(
            f"{choice_label(choice)[:w]:<{w}} {r.n_parameters:>3} {r.n_residuals:>4} "
            f"{0.5 * r.chi2_initial:>10.4g} {info['cost']:>10.4g} "
            f"{info['aicc']:>10.4g} {info['bic']:>10.4g} {effort.n_evaluations:>6} "
            f"{effort.n_runs_requested:>7} {effort.n_runs_computed:>7}{mark}"
        )
    if equal_search and len(fits) > 1:
        lines.append(
            f"equal search for every alternative: {equal_search}; evals = parameter vectors "
            "evaluated, runs = model runs requested, new = runs not in the point store"
        )
    if extra is not None and extra.n_evaluations:
        final = fits[best][1].information()["cost"]
        lines.append(
            f"then, for the chosen alternative only, profiles and refits: "
            f"{extra.n_evaluations} more evaluations, {extra.n_runs_requested} runs "
            f"({extra.n_runs_computed} new); its cost after them {final:.4g}"
        )
    if held_out:
        lines += held_out_lines(fits, held_out, held_out_mode)
    lines += list(notes)
    r = fits[best][1]
    lines.append(
        f"best (*): {choice_label(fits[best][0])}" + (f" (chosen by {rule})" if rule else "")
    )
    lines.append(
        f"{'parameter':<34} {'initial':>9} {'estimate':>10} {'SE':>9} {'95% profile':>21}  label"
    )
    for i, p in enumerate(r.problem.parameters):
        prof = r.profiles[i] if r.profiles else None
        interval = f"[{_fmt(prof.lower)}, {_fmt(prof.upper)}]" if prof else "-"
        lines.append(
            f"{p.name[:34]:<34} {p.initial:>9.4g} {r.values[i]:>10.4g} "
            f"{_fmt(r.uncertainty.standard_errors[i]):>9} {interval:>21}  "
            f"{r.labels[i]}"
        )
    corr = np.array(r.uncertainty.correlations)
    if corr.size:
        k = corr.shape[0]
        pairs = sorted(
            ((abs(corr[a, b]), a, b) for a in range(k) for b in range(a + 1, k)), reverse=True
        )[:3]
        strong = [
            f"{r.problem.parameters[a].name}~{r.problem.parameters[b].name} {corr[a, b]:+.2f}"
            for c, a, b in pairs
            if c > 0.9
        ]
        if strong:
            lines.append("strong correlations: " + "; ".join(strong))
    below = profiles_below_fit(r)
    if below:
        lines.append(
            "NOT CONVERGED: the profiles found a lower chi^2 than the fit ("
            + ", ".join(f"{name}: {c:.5g} at {v:.4g}" for name, v, c in below)
            + f"; the fit's is {r.chi2:.5g}): the intervals are around each profile's lowest "
            "point; raise --max-nfev (or --n-starts) for an estimate at the minimum"
        )
    for line in order_lines(r):
        lines.append(line)
    nc = sum(x.get("status") == "not_converged" for x in r.rows)
    nf = sum(x.get("status") == "failed" for x in r.rows)
    lines.append(
        f"runs at the optimum: {len(r.rows)} ({nc} not converged, {nf} failed); "
        f"model runs requested {n_runs}, computed {n_computed} (the others reused), "
        f"distinct points stored {n_points}; "
        f"wall {wall:.0f} s"
    )
    lines.append(f"calibrated configs: {len(written)} files in {run_dir / 'configs'}")
    return "\n".join(lines)


# an ordering with more bodies than this is shown by its closest challenger only
MANY_ORDERS = 6


def _order_groups(result: Any) -> dict[int, list[int]]:
    """Term indices of each order observation (observation index -> terms)."""
    groups: dict[int, list[int]] = {}
    for i, t in enumerate(result.problem.terms):
        if t.kind == "order":
            groups.setdefault(t.observation, []).append(i)
    return groups


def shown_terms(result: Any) -> list[tuple[int, str]]:
    """The terms a figure shows, with their labels: every term, except that an ordering
    against many bodies is its closest challenger (the smallest predicted margin)."""
    groups = {obs: ix for obs, ix in _order_groups(result).items() if len(ix) > MANY_ORDERS}
    out, done = [], set()
    for i, t in enumerate(result.problem.terms):
        if t.kind == "order" and t.observation in groups:
            if t.observation in done:
                continue
            done.add(t.observation)
            ix = groups[t.observation]
            worst = min(ix, key=lambda j: (_finite(result.predictions[j]), j))
            out.append((worst, f"{result.problem.terms[worst].label} (closest of {len(ix)})"))
        else:
            out.append((i, t.label))
    return out


def _finite(x: float) -> float:
    return float(x) if math.isfinite(float(x)) else -math.inf


def order_lines(result: Any) -> list[str]:
    """One line per order observation: how many of its orderings hold at the optimum and
    the closest (or most violated) challenger."""
    lines = []
    for ix in _order_groups(result).values():
        preds = [float(result.predictions[j]) for j in ix]
        held = sum(
            1 for j, p in zip(ix, preds) if math.isfinite(p) and p >= result.problem.terms[j].margin
        )
        worst = min(range(len(ix)), key=lambda k: (_finite(preds[k]), k))
        term = result.problem.terms[ix[worst]]
        where = term.label.split(": ", 1)[0]  # the observation's label (build_problem)
        other = cfg.body_label(result.problem.specs[term.specs[1]].joints)
        gap = f"{100 * preds[worst]:+.1f} %" if term.relative else f"{preds[worst]:+.2f} mm/s"
        lines.append(f"order {where}: {held} of {len(ix)} hold; closest {other}: {gap}")
    return lines


def profiles_below_fit(result: Any) -> list[tuple[str, float, float]]:
    """(parameter, value, chi^2) of each profile's lowest point that beats the fit's chi^2
    (by more than 1e-6 relative) after the refits allowed: the fit had not converged."""
    out = []
    for par, prof in zip(result.problem.parameters, result.profiles):
        k = min(range(len(prof.chi2)), key=lambda j: prof.chi2[j])
        if prof.chi2[k] < result.chi2 - 1e-6 * max(1.0, abs(result.chi2)):
            out.append((par.name, float(prof.values[k]), float(prof.chi2[k])))
    return out
