# Prefect deployments of the platform (use with a real server: `prefect server start --host 127.0.0.1`,
# PREFECT_API_URL=http://127.0.0.1:4200/api, then `prefect deploy --all` and `prefect worker start --pool local`).
#
# The pull step changes to the project folder, which the entrypoints (flows/*.py) are relative to. Prefect's
# templating has no filters (`| default(...)` stays a literal), only `{{ $ENV_VAR }}`, `{{ prefect.variables.x }}`
# and step outputs, so the folder is TIANGOU_PROJECT: `prefect deploy` bakes in the deployer's value when set,
# else the worker's environment supplies it at run time (unset in both: the run fails at this step). The image
# sets it (/opt/tiangou); from a checkout, `export TIANGOU_PROJECT="$PWD"` before `prefect deploy --all`.
name: tiangou
prefect-version: 3.9.8

pull:
  - prefect.deployments.steps.set_working_directory:
      directory: "{{ $TIANGOU_PROJECT }}"

deployments:
  - name: nightly-ablation-sweep
    description: CAR parameter sweep (conf/sweep.yaml grids), one comparison table per run
    entrypoint: flows/sweep.py:sweep_flow
    parameters: {preset: quick, overrides: []}
    schedules:
      - cron: "0 3 * * *"
        timezone: UTC
    work_pool: {name: local}
  - name: nightly-ablation
    description: the full CAR ablation (6 gaits x 7 variants)
    entrypoint: flows/ablation.py:ablation_flow
    parameters: {preset: quick, overrides: []}
    schedules:
      - cron: "30 3 * * *"
        timezone: UTC
    work_pool: {name: local}
  - name: weekly-transfer
    description: the end-to-end transfer flow on the quick preset
    entrypoint: flows/transfer.py:transfer_flow
    parameters: {preset: quick}
    schedules:
      - cron: "0 4 * * 0"
        timezone: UTC
    work_pool: {name: local}
