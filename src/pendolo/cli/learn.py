"""``pendolo learn``: learn a controller on the Gymnasium vector environment (thesis ch. 19)."""

from __future__ import annotations

import argparse
import math

from pendolo.cli._common import add_json, load, outputs, print_json
from pendolo.errors import InputError

NAME = "learn"
HELP = ("learn a policy on the vector environment (cross-entropy method, numpy) and save it "
        "for --controller policy:FILE")
ORDER = 57

ENVS = ("pendolo/Balance-v0", "pendolo/SwingUp-v0")   # pendolo.gym.learn.ENVS (parser: fast)
MAX_BUDGET_S = 86_400.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", default=ENVS[0], metavar="ID",
                        help=f"the environment: {' or '.join(ENVS)} (default {ENVS[0]})")
    parser.add_argument("--budget-s", type=float, default=180.0, metavar="S",
                        help="wall time of the learning [s], > 0 and at most 86400 "
                             "(default 180); a generation started within it is finished, "
                             "so it runs at least one and can end a generation's time late; "
                             "compiling the environment first is not counted")
    parser.add_argument("--seed", type=int, default=0, metavar="N",
                        help="seed of the search and the episodes, 0 <= N < 2**32 (default 0)")
    parser.add_argument("--hidden", type=int, default=None, metavar="H",
                        help="hidden ReLU units of the policy, 0 to 64; 0: linear (default: "
                             "0 for Balance, 16 for SwingUp)")
    parser.add_argument("-o", "--output", metavar="policy.npz", required=True,
                        help="write the policy file (checked before the learning starts)")
    add_json(parser)


def _check(args: argparse.Namespace) -> None:
    if args.env not in ENVS:
        raise InputError(f"--env must be one of {', '.join(ENVS)}, got {args.env!r}")
    if not (math.isfinite(args.budget_s) and 0.0 < args.budget_s <= MAX_BUDGET_S):
        raise InputError(f"--budget-s must be > 0 s and <= {MAX_BUDGET_S:g} s, got "
                         f"{args.budget_s!r}")
    if not 0 <= args.seed < 2**32:
        raise InputError(f"--seed must be an integer >= 0 and < 2**32, got {args.seed}")
    if args.hidden is not None and not 0 <= args.hidden <= 64:
        raise InputError(f"--hidden must be between 0 and 64, got {args.hidden}")


def run(args: argparse.Namespace) -> int:
    params = load(args)
    _check(args)
    plan = outputs(args, inputs=())
    output = plan.file("-o", args.output, suffixes=(".npz",))
    assert output is not None                       # required by the parser
    from pendolo.controllers.policy_file import policy_bytes
    from pendolo.gym.learn import learn

    result = learn(args.env, budget_s=args.budget_s, seed=args.seed, hidden=args.hidden,
                   params=params)
    plan.add(output, policy_bytes(result.policy))
    written = plan.commit()
    if args.json:
        print_json(result.as_dict() | {"output": str(output)})
        return 0
    last = result.history[-1]
    print(f"Learnt {args.env} in {result.seconds:.1f} s: {result.generations} generations, "
          f"{result.episodes} episodes, {result.env_steps} env steps")
    print(f"  return of the final mean {last['mean_return']:.1f}, best of the last "
          f"generation {last['best_return']:.1f}")
    taus = ", ".join(f"{1e3 * t:.3g}" for t in result.policy.tau_f)
    print(f"  low-passes (cart velocity, rod velocity, duty): {taus} ms")
    for path in written:
        print(f"wrote {path}   (run it: pendolo simulate --controller policy:{path})")
    return 0
