"""From the command line's options and a preset to one SweepConfig and its scenes."""
from __future__ import annotations

import argparse
import dataclasses
import os
import sys

from .. import machine as machinelib
from .. import paths, registry
from .. import scenes as scenelib
from ..presets import PRESETS, parse_threads, thread_ladder
from .cells import BASE, COMPILERS, EMBREE, SweepConfig


def configure(args: argparse.Namespace) -> tuple[SweepConfig, list[scenelib.Scene], list[tuple[str, str]]]:
    name = args.preset
    preset = PRESETS[name]
    known = registry.by_name()
    # A preset that names no variants runs the paper's (and the base): the variants beyond
    # the paper have presets of their own (beyond, cutoff) and --variants.
    variants = args.variants or list(preset.variants or [n for n, v in known.items() if v.group != "future"])
    # Embree is no variant of the registry: asking for it by name asks for its row.
    want_embree = (EMBREE in variants or args.embree or (preset.embree and not args.variants)) and not args.no_embree
    # Embree alone still gets the base: it sets the time-outs and is what Embree is read against.
    variants = [v for v in variants if v != EMBREE] or [BASE]
    for spec in variants:
        try:
            registry.check_spec(spec, known)
        except registry.RegistryError as e:
            raise SystemExit(f"sweep.py: {e}") from None
    compilers = args.compilers or list(preset.compilers or COMPILERS)
    threads = parse_threads(args.threads) if args.threads else list(preset.threads or
                                                                    thread_ladder(machinelib.cpu_count()))
    try:
        catalog = scenelib.catalog(args.manifest)
    except scenelib.ManifestError as e:
        raise SystemExit(f"sweep.py: {e}") from None
    scenes, skipped = scenelib.resolve(args.scenes or list(preset.scenes), catalog)

    def sub_scenes(want):
        if want is None:
            return scenes
        return [s for s in scenes if s.name in want] or scenes[:1]

    sampling = preset.sampling
    if args.min_samples is not None or args.max_samples is not None:
        lo = args.min_samples if args.min_samples is not None else sampling.min_samples
        hi = max(lo, args.max_samples if args.max_samples is not None else sampling.max_samples)
        sampling = dataclasses.replace(sampling, min_samples=lo, max_samples=hi)
    render = convergence = noise = None
    render_scenes, convergence_scenes, noise_scene = [], [], None
    if preset.render and not args.no_render:
        r = preset.render
        render = dataclasses.replace(r, compilers=tuple(c for c in r.compilers if c in compilers) or tuple(compilers[:1]))
        render_scenes = sub_scenes(r.scenes)
    if preset.convergence and not args.no_render:
        cv = preset.convergence
        convergence = dataclasses.replace(
            cv, variants=tuple(v for v in cv.variants if v in variants) or tuple(variants[:1]),
            compilers=tuple(c for c in cv.compilers if c in compilers) or tuple(compilers[:1]))
        convergence_scenes = sub_scenes(cv.scenes)
    if preset.noise and not args.no_noise:
        noise = preset.noise
        found, more = scenelib.resolve([noise.scene], catalog)
        skipped.extend(more)
        noise_scene = found[0] if found else None
    cfg = SweepConfig(
        preset=name, build=os.path.abspath(args.build), manifest=os.path.abspath(args.manifest), device=args.device,
        compilers=compilers, variants=variants, threads=threads, warmup=preset.warmup, reps=preset.reps,
        sampling=sampling, budget_s=args.budget if args.budget is not None else preset.budget_s,
        timeout_factor=preset.timeout_factor, timeout_min=args.timeout_min or preset.timeout_min,
        timeout_max=args.timeout_max or preset.timeout_max, seed=args.seed, build_sweep=preset.sampling.max_samples > 0,
        parallel_only_from=None if args.threads else preset.parallel_only_from,
        variant_threads={} if args.threads else dict(preset.variant_threads), images=not args.no_images,
        render=render, render_scenes=render_scenes, convergence=convergence, convergence_scenes=convergence_scenes,
        noise=noise, noise_scene=noise_scene, verify=preset.verify)
    if want_embree:
        cfg.embree = next((c for c in compilers if os.access(paths.embree_binary(cfg.build, c), os.X_OK)), None)
        if cfg.embree is None:
            print(f"note: no Embree row: {paths.embree_binary(cfg.build, compilers[0])} is not built (install "
                  f"libembree-dev and build again; README \"The Embree row\")", file=sys.stderr)
    return cfg, scenes, skipped
