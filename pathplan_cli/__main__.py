from pathplan_cli.cli import main

main()
