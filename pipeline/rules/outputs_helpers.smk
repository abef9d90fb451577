# Helpers of outputs.smk: the animated runs and their video files (pipeline/animation.py).

ANIMATION_FORMAT = animation.video_format()  # mp4, or gif where no encoder is installed


wildcard_constraints:
    kind="compaction|biaxial",


def animation_files():
    """The video of every run of animations.runs."""
    runs = animation.animated_runs(config)
    return [animation.animation_path(config, run, ANIMATION_FORMAT) for run in runs]


def animation_params(wildcards):
    """Frames per second, frame width (px) and dpi of the videos."""
    block = config["animations"]
    return {k: int(block[k]) for k in ("fps", "width_px", "dpi")}
