#!/usr/bin/env python3
"""Peer for the trajectory comparison: evo's APE (after rigid Umeyama alignment, no scale) and
RPE (translation, consecutive segments of 1 m travelled on the reference) of an estimate
against a reference, both TUM files with the same stamps. Prints one JSON object with evo's
statistics: {"ape": {...}, "rpe": {...}}.

    evo_compare.py REFERENCE.tum ESTIMATE.tum
"""
import copy
import json
import sys

from evo.core import metrics, sync
from evo.core.metrics import PoseRelation, Unit
from evo.tools import file_interface


def main():
    ref = file_interface.read_tum_trajectory_file(sys.argv[1])
    est = file_interface.read_tum_trajectory_file(sys.argv[2])
    ref, est = sync.associate_trajectories(ref, est, max_diff=1e-6)
    aligned = copy.deepcopy(est)
    aligned.align(ref, correct_scale=False)
    ape = metrics.APE(PoseRelation.translation_part)
    ape.process_data((ref, aligned))
    rpe = metrics.RPE(PoseRelation.translation_part, delta=1.0, delta_unit=Unit.meters,
                      all_pairs=False, pairs_from_reference=True)
    rpe.process_data((ref, est))
    out = {
        'pairs': ref.num_poses,
        'ape': ape.get_all_statistics(),
        'rpe': rpe.get_all_statistics(),
        'rpe_segments': len(rpe.error),
    }
    print(json.dumps({k: ({kk: float(vv) for kk, vv in v.items()} if isinstance(v, dict) else v) for k, v in out.items()}))


if __name__ == '__main__':
    main()
