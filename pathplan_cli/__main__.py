from pathplan_cli.cli.app import main

main()
