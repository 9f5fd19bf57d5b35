name: !!python/name:os.system
