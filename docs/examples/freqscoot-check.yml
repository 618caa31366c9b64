# GitHub Actions: fail the build when the design leaves its acceptance bands.
# Copy to .github/workflows/freqscoot-check.yml in the design repository; the design file
# (here designs/scooter-design.toml) carries its bands in an [expect] table.
name: freqscoot check

on:
  push:
  pull_request:

permissions:
  contents: read
  checks: write          # lets the test reporter show the expectations as a check run

jobs:
  design-check:
    runs-on: ubuntu-latest
    env:
      # What pip installs: a release, a git URL (git+https://…/freqscoot.git@v0.1.0) or a wheel.
      FREQSCOOT: freqscoot
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Install freqscoot
        run: python -m pip install "$FREQSCOOT"
      - name: Check the design
        run: freqscoot check --config designs/scooter-design.toml --junit reports/freqscoot-check.xml
      - name: Show the expectations as test results
        if: always()
        uses: dorny/test-reporter@v1
        with:
          name: freqscoot design check
          path: reports/freqscoot-check.xml
          reporter: java-junit
      - name: Keep the JUnit file
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: freqscoot-check
          path: reports/freqscoot-check.xml
