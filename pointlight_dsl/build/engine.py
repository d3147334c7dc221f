"""``pldc build``: plan, run the jobs on an executor, write, record.

The parent process alone writes: each finished job's files go into OUTDIR
atomically (no link followed out of it), then the manifest is rewritten
atomically, so a kill at any moment leaves a manifest that names only
files that are there.  Files of specs that are gone are removed at the end,
and only if no entry of this build claims them (a renamed spec, or two
displays that swapped names, keep every output).
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path
from typing import Any, Sequence

from .. import backends
from ..design import build as design_build
from ..diagnostics import Diagnostic, SpecError
from ..backends.estimate import free_bytes
from ..spec.limits import human_bytes
from ..output import Outputs
from ..progress import Progress
from . import manifest, plan
from .executors import Executor, Result, make_executor, scratch_folder, sweep_scratch
from .index import display_info, index_markdown
from .lock import OutdirLock
from .report import BuildReport
from .plan import (
    INDEX_NAME,
    MANIFEST_NAME,
    Task,
    backend_options,
    compiler_sha256,
    discover,
    job_key,
    load_item,
    options_json,
    primary_path,
    refuse_outdir_holding_specs,
    spec_root_text,
)


def build(
    root: str | Path,
    outdir: str | Path,
    backend_names: Sequence[str] | None = None,
    jobs: int | None = None,
    progress: bool = True,
    backend_args: dict[str, list[str]] | None = None,
    executor: Executor | None = None,
) -> BuildReport:
    """Build every spec under ``root`` with each backend into ``outdir``.

    ``backend_args`` gives a backend options as on the command line
    ({"mp4": ["--lossless"]}); the others take their defaults.  ``executor``
    runs the jobs (default: this process for ``jobs=1``, else a local pool).

    Returns what was built, skipped, removed and what failed; a bad spec does
    not stop the others.  A second build into the same ``outdir`` at the same
    time is refused (SpecError naming the holder's pid).
    """
    start = time.monotonic()
    root, outdir = Path(root), Path(outdir)
    if not root.is_dir():
        raise SpecError(Diagnostic("not a folder", file=str(root)))
    if outdir.exists() and not outdir.is_dir():
        raise SpecError(Diagnostic("the output folder is not a folder", file=str(outdir)))
    names = list(backend_names) if backend_names else list(backends.BACKENDS)
    options = backend_options(names, backend_args)
    specs = discover(root, exclude=[outdir])
    refuse_outdir_holding_specs(root, outdir)
    if not specs and manifest.read(outdir) is None:
        raise SpecError(Diagnostic("no .toml or .json specs found", file=str(root)))
    outdir.mkdir(parents=True, exist_ok=True)
    with OutdirLock(outdir):
        report = _Build(root, outdir, names, options, progress).run(specs, jobs, executor)
    report.seconds = time.monotonic() - start
    return report


class _Build:
    def __init__(self, root: Path, outdir: Path, names: list[str], options: dict, progress: bool):
        self.root, self.outdir, self.names, self.options, self.progress = root, outdir, names, options, progress
        self.opts_json = {n: options_json(o) for n, o in options.items()}
        self.report = BuildReport()
        old = manifest.read(outdir) or {"outputs": [], "specs": {}}
        self.old = old
        self.old_designs = old.get("designs") or {}
        self.old_entries = {(e["spec"], e["backend"]): e for e in old["outputs"]}
        self.old_specs = old.get("specs", {})
        self.spec_root = spec_root_text(root, outdir)
        self.entries: dict[tuple[str, str], dict[str, Any]] = {}
        self.spec_info: dict[str, dict[str, Any]] = {}
        self._diags: dict[tuple[str, str], tuple[list, list]] = {}
        self._write_cost_s = 0.0
        self._last_write = 0.0
        self._live: set[str] = set()

    def run(self, specs: list[Path], jobs: int | None, executor: Executor | None) -> BuildReport:
        report = self.report
        recorded = [rel for e in self.old_entries.values() for rel in e["files"]]
        sweep_scratch(self.outdir)  # a killed build's workers' scratch
        manifest.sweep_temporaries(self.outdir, [*recorded, MANIFEST_NAME, INDEX_NAME])
        # A design file stands for its conditions, one input each (design/build.py).
        self.inputs, design_errors, self.failed_designs = design_build.library_inputs(self.root, specs)
        report.errors.extend(design_errors)
        report.failed.extend(self.failed_designs)
        spec_rels = [i.rel for i in self.inputs]
        tasks = self._plan(self.inputs)
        done = 0
        # Scratch inside OUTDIR: what a kill left there is removed here, and at the end.
        executor = executor or make_executor(jobs, len(tasks), scratch_folder(self.outdir))
        with Progress(len(tasks), "build", enabled=self.progress and bool(tasks)) as bar:
            try:
                with executor:
                    for t in tasks:
                        executor.submit(t)
                    for result in executor.results():
                        self._take(result)
                        done += 1
                        bar.update()
            except KeyboardInterrupt as e:
                report.interrupted = "SIGTERM" if type(e).__name__ == "Terminated" else "SIGINT"
                report.not_run = len(tasks) - done
        sweep_scratch(self.outdir)
        for t in tasks:  # reported in task order, not completion order
            warnings, errors = self._diags.get((t.spec, t.backend), ([], []))
            report.warnings.extend(warnings)
            report.errors.extend(errors)
        live = set(spec_rels)
        # The conditions of a design that did not load keep their outputs.
        live |= {spec for spec, _ in self.old_entries if spec.split(design_build.SEPARATOR)[0] in self.failed_designs}
        self._finish(live)
        report.built.sort()
        report.skipped.sort()
        return report

    def _plan(self, inputs: list) -> list[Task]:
        report, tasks = self.report, []
        claimed: dict[str, str] = {}  # primary output -> spec that makes it
        for item in inputs:
            path, rel = item.path, item.rel
            if not manifest.relative_ok(rel):
                report.errors.append(Diagnostic("a control character in the spec's path: its outputs could not be named; rename it", file=repr(str(path))))
                report.failed.append(rel)
                continue
            try:
                sha = hashlib.sha256(item.read()).hexdigest()
            except SpecError as e:
                report.errors.extend(e.diagnostics)
                report.failed.append(rel)
                continue
            stale = []
            for n in self.names:
                key = job_key(sha, n, self.opts_json[n])
                entry = self.old_entries.get((rel, n))
                if entry is not None and entry["key"] == key and manifest.files_intact(self.outdir, entry):
                    self.entries[(rel, n)] = entry
                    claimed.setdefault(entry["path"], rel)
                    report.skipped.append(entry["path"])
                else:
                    stale.append(n)
            if not stale and self.old_specs.get(rel, {}).get("sha256") == sha:
                self.spec_info[rel] = self.old_specs[rel]
                continue
            try:
                display, source, warnings = load_item(item)
            except SpecError as e:
                report.errors.extend(e.diagnostics)
                report.failed.extend(f"{rel} ({n})" for n in stale)
                continue
            report.warnings.extend(warnings)
            sha = getattr(source, "sha256", sha)  # if the file changed under us: what was compiled
            self.spec_info[rel] = {"sha256": sha, "display": display_info(display, source)}
            for n in stale:
                primary = primary_path(rel, display.name, n)
                other = claimed.get(primary)
                if other is not None and other != rel:
                    report.errors.append(
                        Diagnostic(
                            f"output '{primary}' is also built from '{other}'",
                            file=str(path),
                            pointer="/display/name",
                            hint="give one of the two displays another name",
                        )
                    )
                    report.failed.append(f"{rel} ({n})")
                    continue
                claimed[primary] = rel
                # No IR in the task: the worker compiles the spec again, so that
                # the parent holds one display at a time, whatever the library's size.
                keep = source if item.condition is not None else None  # a condition's bytes are in memory already
                tasks.append(
                    Task(rel, n, job_key(sha, n, self.opts_json[n]), primary, None, keep, self.options[n], spec_path=str(path), spec_sha256=sha)
                )
            del display, source
        return tasks

    def _take(self, result: Result) -> None:
        """One finished job: write its files, record it (the manifest at once)."""
        t, report = result.task, self.report
        # Backends name the spec by its path in the library; the user wants the file.
        where = str(self.root / t.spec)
        warnings = [d.in_file(where) if d.file == t.spec else d for d in result.warnings]
        errors = [d.in_file(where) if d.file == t.spec else d for d in result.errors]
        self._diags[(t.spec, t.backend)] = (warnings, errors)
        if result.internal is not None:
            report.internal.append(f"{where}: error: internal error in backend '{t.backend}': {result.internal}")
            report.failed.append(f"{t.spec} ({t.backend})")
            return
        if not errors:
            try:
                self._write(result)
            except SpecError as e:
                errors.extend(e.diagnostics)
        if errors:
            report.failed.append(f"{t.spec} ({t.backend})")
            return
        self.entries[(t.spec, t.backend)] = {
            "path": t.primary,
            "spec": t.spec,
            "spec_sha256": t.sha256,
            "backend": t.backend,
            "options": self.opts_json[t.backend],
            "compiler_version": plan.__version__,  # read at run time: tests change it
            "compiler_sha256": compiler_sha256(),
            "key": t.key,
            "sha256": result.files.get(t.primary),
            "files": dict(sorted(result.files.items())),
        }
        report.built.append(t.primary)
        self._record(final=False)

    def _write(self, result: Result) -> None:
        targets = {}
        for rel in result.data:
            path = manifest.inside(self.outdir, rel)
            if path is None or rel not in result.files:
                raise SpecError(Diagnostic(f"refused: the job's output '{rel}' would leave the output folder (a link on the way?)", file=str(self.outdir / rel)))
            targets[rel] = path
        if result.task.primary not in targets:
            raise SpecError(Diagnostic("the job wrote no file", file=str(self.outdir / result.task.primary)))
        need = sum(len(d) for d in result.data.values())
        free = free_bytes(targets[result.task.primary])
        if free is not None and need > free:
            raise SpecError(Diagnostic(f"needs {human_bytes(need)}, and the disk has {human_bytes(free)} free", file=str(targets[result.task.primary])))
        outputs = Outputs(targets[result.task.primary], follow_links=False)
        with outputs:
            for rel, data in result.data.items():
                with outputs.open(targets[rel]) as f:
                    f.write(data)

    def _merged(self, final: bool) -> tuple[list[dict[str, Any]], dict[str, Any]]:
        entries = dict(self.entries)
        specs = dict(self.spec_info)
        for key, entry in self.old_entries.items():
            if key in entries:
                continue
            if final and not self.report.interrupted and key[0] not in self._live:
                continue  # its spec is gone: dropped (its files go, unless claimed)
            entries[key] = entry
            if key[0] not in specs and key[0] in self.old_specs:
                specs[key[0]] = self.old_specs[key[0]]
        built = {spec for spec, _ in entries}
        return list(entries.values()), {k: v for k, v in specs.items() if k in built}

    def _record(self, final: bool) -> None:
        # Rewritten after each job, unless writing it costs more than a fifth
        # of the time since the last write (very large libraries).
        now = time.monotonic()
        if not final and now - self._last_write < 4 * self._write_cost_s:
            return
        entries, specs = self._merged(final)
        designs = self._designs if final else self.old_designs
        manifest.write_if_changed(self.outdir / MANIFEST_NAME, manifest.text(self.spec_root, entries, specs, designs))
        self._last_write = time.monotonic()
        self._write_cost_s = self._last_write - now

    def _finish(self, live: set[str]) -> None:
        self._live = live
        entries, specs = self._merged(final=True)
        if not self.report.interrupted:
            claimed = {rel for e in entries for rel in e["files"]}
            gone = {rel for e in self.old_entries.values() for rel in e["files"]} - claimed
            self.report.removed = manifest.remove(self.outdir, gone)
        self._designs = self.old_designs
        if entries or self.old_entries:
            if not self.report.interrupted:
                by_key = {(e["spec"], e["backend"]): e for e in entries}
                self._designs = design_build.write_conditions(
                    self.outdir, self.inputs, by_key, self.old, manifest.write_if_changed,
                    lambda rels: self.report.removed.extend(manifest.remove(self.outdir, rels)),
                    list(backends.BACKENDS), self.failed_designs,
                )
            self._write_cost_s = 0.0
            self._record(final=True)
            text = manifest.text(self.spec_root, entries, specs, self._designs)
            manifest.write_if_changed(self.outdir / INDEX_NAME, index_markdown(json.loads(text)))
