# Zero to JupyterHub (the JupyterHub Helm chart) for a class taking rlcourse,
# beyond one machine:
#
#     helm upgrade --install rlcourse jupyterhub/jupyterhub --values values.yaml
#
# NOT RUN HERE: no Kubernetes cluster was available, so this file has never
# been deployed; only deploy/jupyterhub/ (one machine) is tested, by
# tests/test_hub.py. It uses only keys of the chart's documented
# configuration reference (singleuser.image, .cpu, .memory, .defaultUrl,
# .extraEnv, .lifecycleHooks, .startTimeout; cull). Authentication is left
# to you (hub.config), as is storage (the chart's default: one volume per user).
#
# The sizes come from benchmarks/bench_classroom.py's quiet run on a 2-core
# machine (environment-notes.md, "A room's load (sizing)", has the table and
# the machine's speed): a kernel holding notebook 04's explorer peaked at
# about 225 MB and its server at about 132 MB; notebook 04 as a whole peaks at
# 394 MB; one new release of a slider costs about 0.3 CPU seconds. With
# everyone releasing at once, 4 students on 2 cores waited 0.87 s at p95 and
# 8 students 1.58 s. A guarantee of 0.5 CPU packs two students per core (p95
# under 1 s when all move together). The limit of 1 CPU lets one student's
# release use a whole core when the node has it free.
singleuser:
  image:
    # An image with the course installed (pip install -c constraints.txt
    # ".[lab]" into the image's environment) and the student copies written to
    # /srv/rlcourse/student (python -m rlcourse.student notebooks
    # /srv/rlcourse/student), outside the home, which the user's volume covers.
    name: registry.example.org/rlcourse-singleuser
    tag: "0.1.0"
  defaultUrl: /lab
  startTimeout: 300
  cpu:
    guarantee: 0.5
    limit: 1
  memory:
    guarantee: 512M
    limit: 1G
  extraEnv:
    SDL_VIDEODRIVER: dummy
  # The student copies into ~/rlcourse at each start, never over a file that
  # is already there (cp -n): as deploy/jupyterhub/jupyterhub_config.py does.
  lifecycleHooks:
    postStart:
      exec:
        command:
          - sh
          - -c
          - mkdir -p "$HOME/rlcourse" && cp -Rn /srv/rlcourse/student/. "$HOME/rlcourse/"

# Idle servers stopped after an hour without activity, checked every 10 minutes.
cull:
  enabled: true
  timeout: 3600
  every: 600
