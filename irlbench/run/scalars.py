"""TensorBoard scalars of a run (`--set run.tensorboard=true`, or `tensorboard: true` in a suite file).

Written beside the run's own files, in <run folder>/tensorboard/, as SB3 and imitation do: evaluation rows
under eval/ and the algorithm's training metrics under train/, both against the run's progress (env steps
for online methods, gradient updates for offline ones). evals.csv and metrics.jsonl stay the record the
tables read; these event files are for looking at a run while it goes. tensorboard is an optional extra
(`pip install irlbench[tensorboard]`).
"""

from __future__ import annotations

from pathlib import Path

from irlbench.common.errors import UserError

EVAL_SCALARS = ("return_mean", "return_std", "length_mean", "normalised")


def require_tensorboard() -> None:
    """Fail before a run starts (one line) when the option is on and the package is missing."""
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        raise UserError("run.tensorboard=true needs the tensorboard package: pip install 'irlbench[tensorboard]' "
                        "(or set run.tensorboard=false)") from None


class ScalarLog:
    """One SummaryWriter per run, writing into `log_dir` (the run folder's tensorboard/). `resume_from`: the
    progress of the checkpoint a resumed run starts from; events at or after it (written after that checkpoint
    by the interrupted process) are purged, as the rows of evals.csv after it are."""

    def __init__(self, log_dir: Path, resume_from: int | None = None):
        from torch.utils.tensorboard import SummaryWriter  # needs the optional tensorboard package

        self.writer = SummaryWriter(str(log_dir), purge_step=resume_from)

    def evaluation(self, row: dict, step: int) -> None:
        """Log one evaluation row's scalars."""
        for key in EVAL_SCALARS:
            value = row.get(key)
            if value is not None:
                self.writer.add_scalar(f"eval/{key}", float(value), step)
        self.writer.add_scalar("time/wall_s", float(row["wall_s"]), step)
        self.writer.flush()  # an evaluation is rare: make it visible at once

    def training(self, metrics: dict, step: int) -> None:
        """Log one iteration's training metrics."""
        for key, value in metrics.items():
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                self.writer.add_scalar(f"train/{key}", float(value), step)

    def close(self) -> None:
        """Flush and close the event file."""
        self.writer.close()
