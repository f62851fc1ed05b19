# docker compose -f docker/compose.yaml run --rm study      (or: smoke, tests, sweep)
# docker compose -f docker/compose.yaml up tensorboard      (http://localhost:6006)
x-pudrive: &pudrive
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: pudrive
  volumes:
    - ../runs:/runs

services:
  study:
    <<: *pudrive
    command: ["study", "configs/study.yaml", "--set", "output=/runs/study"]
  smoke:
    <<: *pudrive
    command: ["study", "configs/smoke.yaml", "--set", "output=/runs/smoke"]
  tests:
    # The README's test command inside the image (torch and the project are installed
    # already): the test extra (pytest, ruff, hadolint, Ray, MkDocs), then pytest, with
    # the tests and what they read (docker/, docs/, mkdocs.yml) mounted.
    <<: *pudrive
    volumes:
      - ../tests:/opt/pudrive/tests:ro
      - ../docker:/opt/pudrive/docker:ro
      - ../docs:/opt/pudrive/docs:ro
      - ../mkdocs.yml:/opt/pudrive/mkdocs.yml:ro
    entrypoint: ["sh", "-c", ".venv/bin/pip install -e '.[test]' && .venv/bin/python -m pytest"]
  sweep:
    <<: *pudrive
    command: ["sweep", "configs/sweep.yaml", "--set", "output=/runs/sweep"]
  tensorboard:
    <<: *pudrive
    entrypoint: ["tensorboard", "--logdir", "/runs", "--host", "0.0.0.0", "--port", "6006"]
    ports:
      - "6006:6006"
