# Snakemake profile for a SLURM cluster (snakemake-executor-plugin-slurm: pip install -e '.[slurm]').
#   snakemake --profile profiles/slurm
# Every job goes to sbatch with the threads, mem_mb and runtime (minutes) of its rule, taken from
# the `resources:` block of config/config.yaml. Account and partition: uncomment below, or give
# them per run: --default-resources slurm_account=ACC slurm_partition=PART
executor: slurm
jobs: 50                      # jobs queued or running at once
latency-wait: 60              # s to wait for outputs on a shared filesystem
retries: 1                    # resubmit a failed job once (solver runs resume from checkpoints)
rerun-incomplete: true
keep-going: true
printshellcmds: true
default-resources:
  mem_mb: 4000                # MB, for rules that give none
  runtime: 60                 # minutes
  # slurm_account: my_project
  # slurm_partition: compute
