name: my run
