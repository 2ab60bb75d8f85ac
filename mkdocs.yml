# The documentation site: `make docs` (mkdocs build --strict: a broken link or a missing page
# is an error). The pages are the Markdown files under docs/, beside the saved results they cite.
site_name: coopmanip
site_description: Adaptive cooperative manipulation, reproduced and beyond
docs_dir: docs
site_dir: out/site
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
markdown_extensions: [tables, admonition, toc]
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: null  # the docstrings are prose and formulas, not sections
            show_source: false
            members_order: source
            show_root_heading: true
            heading_level: 3
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts: concepts.md
  - How-to guides: howto.md
  - The command line: guide.md
  - Theory: theory.md
  - The paper reproduced: reproduce.md
  - Beyond the paper:
      - Torque allocation: allocation.md
      - The rigid-chain law: rigid-chain-law.md
      - Comparison: compare.md
      - Campaigns and tuning: campaigns-and-tuning.md
      - Arms that differ from their model: realism.md
      - Faults without torque sensors: faults-without-sensors.md
      - Redundant arms: redundant-arms.md
      - The team as agents: agents.md
  - Speed: speed.md
  - Design notes: design.md
  - Results:
      - The saved results: results.md
      - Reproduction report: reproduction/REPORT.md
      - Comparison table: comparison/summary.md
      - "Targets: rigid-chain": targets/rigid-chain/summary.md
      - "Targets: rigid-chain-more": targets/rigid-chain-more/summary.md
      - "Targets: held out": targets/rigid-chain-heldout/summary.md
      - "Targets: lab arms": targets/rigid-chain-lab/summary.md
      - "Targets: lab arms, held out": targets/rigid-chain-lab-heldout/summary.md
      - "Comparison on lab arms": comparison-lab/summary.md
      - "Comparison on lab arms, friction compensated": comparison-lab-friction/summary.md
      - "Campaign: paper-faults": campaigns/paper-faults/summary.md
      - "Campaign: rigid-chain tuned": campaigns/rigid-chain-tuned/summary.md
      - "Campaign: paper-faults on lab arms": campaigns/paper-faults-lab/summary.md
      - "Targets: redundant arms": targets/redundant/summary.md
      - "Targets: redundant arms, held out": targets/redundant-heldout/summary.md
      - "Campaign: panda-faults": campaigns/panda-faults/summary.md
      - "The team as agents": agents/summary.md
  - Scenario reference: scenario-reference.md
  - API reference: api.md
  - Changelog: changelog.md
